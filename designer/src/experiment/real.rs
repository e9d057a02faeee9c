//! Real robots' runs into an experiment: the manifest `runs.csv` of tracked runs, each scored
//! by the mission's objective ([`super::tracking`]) and kept as the model `real` of its design.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use super::{Layout, Plan, Planned, REAL_MODEL, tracking};
use crate::evaluate::scenario::load_mission;

/// The first line of `runs.csv`, the manifest of real runs.
const MANIFEST_HEADER: &str = "design,file,case,beacon_start_step";

/// Scores the tracked runs that `dir/runs.csv` lists and makes them the real scores of the
/// experiment's designs, all or none (every row scored, every result read, before any is
/// written). Gives one line per design changed, to show.
pub fn import(plan: &Plan, layout: &Layout, dir: &Path) -> Result<Vec<String>> {
    // The experiment's own plan and mission files, as its other modes check them (found by the
    // thirteenth probe): real runs scored on a mission edited since would sit beside simulated
    // runs of the original, or go into an experiment of another plan.
    layout.check(plan)?;
    let manifest = dir.join("runs.csv");
    let text = crate::files::read_text(&manifest, crate::files::limit::LIST, "manifest")?;
    // Spreadsheets on some systems begin a CSV with a byte-order mark: no part of the header.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let designs = plan.planned();
    let mut scores: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    let mut listed = BTreeMap::new();
    // Blank lines and `#` comments aside, the header comes first: without it, the first run
    // would be taken for one and dropped.
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    match lines.next() {
        Some((_, header)) if crate::text::csv_fields(header).is_ok_and(|f| f.iter().eq(MANIFEST_HEADER.split(','))) => {
        }
        Some((n, found)) => bail!(
            "{}, line {}: expected the header `{MANIFEST_HEADER}`, found `{}`",
            manifest.display(),
            n + 1,
            crate::text::printable_line(found)
        ),
        None => bail!(
            "{}: no runs listed (expected the header `{MANIFEST_HEADER}`, then one run per line)",
            manifest.display()
        ),
    }
    // Each mission read once, however many runs it has.
    let mut missions: BTreeMap<&str, sim_hal::Mission> = BTreeMap::new();
    for (n, line) in lines {
        let at = format!("{}, line {}", manifest.display(), n + 1);
        let owned = crate::text::csv_fields(line).map_err(|e| anyhow::anyhow!("{at}: {e}"))?;
        let f: Vec<&str> = owned.iter().map(|f| f.as_ref()).collect();
        if f.len() != 4 {
            bail!("{at}: {} fields, expected the 4 of {MANIFEST_HEADER}", f.len());
        }
        let id = crate::text::whole_number_field(f[0], "design id").map_err(|e| anyhow::anyhow!("{at}: {e}"))?;
        let file = dir.join(f[1]);
        let p = designs.get(id).with_context(|| format!("{at}: no design {id} in the plan"))?;
        if !missions.contains_key(p.mission.as_str()) {
            missions.insert(&p.mission, load_mission(&p.mission)?);
        }
        let mission = &missions[p.mission.as_str()];
        let text =
            crate::files::read_text(&file, crate::files::limit::DATA, "tracking file").with_context(|| at.clone())?;
        // One tracked run counted twice would weigh twice in the statistics (or count for two
        // designs): the same file, however it is named or linked, or a copy of it, is refused
        // on a second line.
        let earlier: &mut Vec<(usize, PathBuf)> =
            listed.entry((text.len(), crc32fast::hash(text.as_bytes()))).or_default();
        for (first, path) in earlier.iter() {
            // The checksums agree: the texts decide (a file read again is as it was read).
            let same = crate::files::read_text(path, crate::files::limit::DATA, "tracking file")?;
            if same == text {
                bail!(
                    "{}, lines {first} and {}: the tracked run {} is listed twice: {} and {} hold the same run (one \
                     file, or a copy of it)",
                    manifest.display(),
                    n + 1,
                    f[1],
                    path.display(),
                    file.display()
                );
            }
        }
        earlier.push((n + 1, file.clone()));
        let steps = tracking::read(&text, &file.display().to_string()).with_context(|| at.clone())?;
        let start = match f[3] {
            "" => None,
            step => {
                Some(step.parse().with_context(|| format!("{at}: beacon_start_step {step:?} is not a step number"))?)
            }
        };
        let case = if f[2].is_empty() { None } else { Some(f[2]) };
        let score = tracking::score(mission, &steps, case, start, tracking::Given::MANIFEST)
            .with_context(|| format!("{at}: {}", file.display()))?;
        scores.entry(id).or_default().push(score);
    }
    if scores.is_empty() {
        bail!("{}: no runs listed after the header", manifest.display());
    }
    replace_real_scores(layout, &designs, scores)
}

/// Gives each design of `scores` those real scores, and every other design none: every row
/// scored and every result read before any is written, so that an import that fails on its
/// input changes nothing. The manifest lists every real run of the experiment (so that no run
/// counts for two designs across two imports, and real scores are never a mix of two
/// manifests).
fn replace_real_scores(layout: &Layout, designs: &[Planned], scores: BTreeMap<usize, Vec<f64>>) -> Result<Vec<String>> {
    let mut changed = Vec::new();
    for (id, real) in &scores {
        let mut result = layout.read_result(&designs[*id])?;
        result.scores.insert(REAL_MODEL.into(), real.clone());
        changed.push((
            *id,
            result,
            format!(
                "design {id}: real scores {}",
                real.iter().map(|s| hal::limits::Shown(*s).to_string()).collect::<Vec<_>>().join(", ")
            ),
        ));
    }
    for mut result in layout.results()? {
        if scores.contains_key(&result.id) || result.scores.remove(REAL_MODEL).is_none() {
            continue;
        }
        let said =
            format!("design {}: no real runs (the manifest lists none; its earlier ones are removed)", result.id);
        changed.push((result.id, result, said));
    }
    let mut files = Vec::new();
    for (id, result, _) in &changed {
        let planned = designs.get(*id).with_context(|| format!("design {id}: not in the plan"))?;
        files.push((layout.result(planned), serde_json::to_string_pretty(result)?));
    }
    let staged: Vec<(&Path, &[u8])> = files.iter().map(|(p, t)| (p.as_path(), t.as_bytes())).collect();
    crate::files::write_all_atomic(&staged)?;
    Ok(changed.into_iter().map(|(_, _, said)| said).collect())
}
