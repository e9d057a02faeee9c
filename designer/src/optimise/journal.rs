//! A design's checkpoint: every evaluation journaled, saved atomically every few seconds, on
//! Ctrl-C and at the end (see [`crate::optimise::design`] for how a design resumes from it).
//!
//! The file: the magic `GDCK`, a postcard body (the version, the request, the evaluations, then
//! what each version appends), and the body's CRC-32.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Result, anyhow, bail};
use serde::{Deserialize, Serialize};

use crate::files::write_atomic;
use crate::optimise::design::{Optimizer, Request};

const MAGIC: &[u8; 4] = b"GDCK";
/// Version 2 appends the design's wall time so far (seconds, f64) after the checkpoint's body;
/// version 3 appends a fingerprint of the mission and model files after that (u32, see
/// [`inputs_fingerprint`]); version 4 then the checkpoint's own absolute path, where it was
/// written (a string: a copy or a move is told from the file its design wrote). Version 5 is
/// version 4's layout, written by the revised optimisers ([`OPTIMISERS_REVISED`]). Versions 1
/// to 4 still resume, but not an iterated F-race's or an evolution's.
const JOURNAL_VERSION: u32 = 5;

/// The first version whose iterated F-race follows irace 3.5 where docs/semantics.md's D12-D16
/// say, and whose evolution mutates EvoStick's genes (D8; both the fourteenth session). Before
/// it, both drew other candidates after their first iteration or generation, and a journal is
/// keyed by candidate number: resumed, it would hand one candidate's scores to another.
pub const OPTIMISERS_REVISED: u32 = 5;
const SAVE_EVERY: Duration = Duration::from_secs(5);

/// The longest wall time a checkpoint may record (ten years): more is a corrupt file, and would
/// overflow when this process's time is added.
const MAX_WALL_S: f64 = 3.2e8;

/// Whether the file `path` begins as a design's checkpoint does (its magic bytes).
pub fn is_checkpoint(path: &Path) -> bool {
    use std::io::Read as _;
    let mut head = [0u8; 4];
    std::fs::File::open(path).and_then(|mut f| f.read_exact(&mut head)).is_ok() && &head == MAGIC
}

/// A checkpoint file's bytes: the magic, `body`, and the body's CRC-32.
pub(super) fn framed(body: &[u8]) -> Vec<u8> {
    let mut bytes = MAGIC.to_vec();
    bytes.extend_from_slice(body);
    bytes.extend_from_slice(&crc32fast::hash(body).to_le_bytes());
    bytes
}

#[derive(Debug, Serialize, Deserialize)]
pub(super) struct Checkpoint {
    pub(super) version: u32,
    pub(super) request: Request,
    /// (candidate, run index, score), in the order they were run.
    pub(super) evaluations: Vec<(u32, u32, f64)>,
}

/// A checkpoint's request, and where the checkpoint was written (when it says: version 4 on).
#[derive(Debug, Clone)]
pub struct Saved {
    /// The design it continues.
    pub request: Request,
    /// The journal version it was written in.
    pub version: u32,
    /// The checkpoint's absolute path when it was written: another path means a copy or a move.
    pub written_at: Option<PathBuf>,
}

/// Reads the request of a checkpoint file.
pub fn read_checkpoint(path: &Path) -> Result<Saved> {
    let loaded = load_checkpoint(path)?;
    Ok(Saved { version: loaded.checkpoint.version, request: loaded.checkpoint.request, written_at: loaded.written_at })
}

/// A checkpoint file, read and checked.
struct Loaded {
    checkpoint: Checkpoint,
    /// The design's wall time before.
    earlier: Duration,
    fingerprint: Option<u32>,
    written_at: Option<PathBuf>,
}

/// A CRC-32 of what the design's mission and model say: the bytes of each that is a file, the
/// name of each that is built in. A resumed design whose mission file was edited since its
/// checkpoint would otherwise mix the runs of two missions without a word.
fn inputs_fingerprint(request: &Request) -> u32 {
    let mut hasher = crc32fast::Hasher::new();
    for name in [&request.mission, &request.model] {
        let path = Path::new(name);
        let bytes = path.is_file().then(|| crate::files::read_bounded(path, crate::files::limit::CONFIG, "file").ok());
        match bytes.flatten() {
            Some(bytes) => hasher.update(&bytes),
            None => hasher.update(name.as_bytes()),
        }
        hasher.update(&[0]);
    }
    hasher.finalize()
}

/// A checkpoint, the wall time it records, and the fingerprint of its inputs (version 3 on).
fn load_checkpoint(path: &Path) -> Result<Loaded> {
    use fsm_format::binary::postcard_problem;
    let bad = |why: &str| anyhow!("{} is not a usable design checkpoint: {why}", path.display());
    // The magic bytes are looked at first: a wrong file is refused before it is read whole.
    let bytes = crate::files::read_checked(path, crate::files::limit::DATA, "checkpoint", |head| {
        if head.starts_with(MAGIC) { Ok(()) } else { Err(bad("wrong magic bytes")) }
    })?;
    if bytes.len() < 8 {
        return Err(bad("truncated"));
    }
    let (body, crc) = bytes[4..].split_at(bytes.len() - 8);
    if crc32fast::hash(body) != u32::from_le_bytes(crc.try_into().expect("4 bytes")) {
        return Err(bad("checksum mismatch (corrupt or truncated)"));
    }
    let (checkpoint, rest): (Checkpoint, _) = postcard::take_from_bytes(body).map_err(|e| bad(postcard_problem(&e)))?;
    let (earlier_s, fingerprint, written_at) = match checkpoint.version {
        1 if rest.is_empty() => (0.0, None, None),
        2 => (postcard::from_bytes::<f64>(rest).map_err(|e| bad(postcard_problem(&e)))?, None, None),
        3 => {
            let (s, f) = postcard::from_bytes::<(f64, u32)>(rest).map_err(|e| bad(postcard_problem(&e)))?;
            (s, Some(f), None)
        }
        4 | 5 => {
            let (s, f, at) = postcard::from_bytes::<(f64, u32, String)>(rest).map_err(|e| bad(postcard_problem(&e)))?;
            (s, Some(f), Some(PathBuf::from(at)))
        }
        v => return Err(bad(&format!("version {v}, this build reads 1 to {JOURNAL_VERSION}"))),
    };
    if !(0.0..=MAX_WALL_S).contains(&earlier_s) {
        return Err(bad(&format!("wall time {} s, expected 0 to {MAX_WALL_S} s", hal::limits::Shown(earlier_s))));
    }
    check_contents(&checkpoint).map_err(|why| bad(&why))?;
    let earlier = Duration::from_secs_f64(earlier_s);
    Ok(Loaded { checkpoint, earlier, fingerprint, written_at })
}

/// What the CRC cannot vouch for (a checkpoint written by hand, or by a tool): a budget the
/// command line would refuse, a score no simulation gives, one run recorded with two scores
/// (runs are deterministic: a run recorded twice has one score).
fn check_contents(checkpoint: &Checkpoint) -> Result<(), String> {
    let budget = checkpoint.request.budget;
    if !(1..=crate::experiment::MAX_BUDGET).contains(&budget) {
        return Err(format!("budget {budget}, expected 1 to {}", crate::experiment::MAX_BUDGET));
    }
    let mut seen = HashMap::new();
    for &(candidate, run, score) in &checkpoint.evaluations {
        if !(score.abs() <= crate::experiment::MAX_SCORE) {
            return Err(format!(
                "candidate {candidate}, run {run}: score {}, not a simulation's",
                hal::limits::Shown(score)
            ));
        }
        if let Some(first) = seen.insert((candidate, run), score).filter(|&first| first != score) {
            return Err(format!("candidate {candidate}, run {run} is recorded with two scores, {first} and {score}"));
        }
    }
    Ok(())
}

/// A checkpoint an earlier build's optimiser wrote (a journal version before 5):
/// its candidates are not this build's, so it cannot be resumed. Each command says what to do.
#[derive(Debug, Clone, thiserror::Error)]
#[error(
    "checkpoint {} was written by an earlier build (journal version {version}), whose {change} \
     (docs/semantics.md, {rows}): its scores are not this build's",
    path.display()
)]
pub struct Outdated {
    /// The checkpoint.
    pub path: PathBuf,
    /// Its version.
    pub version: u32,
    /// What changed since: "iterated F-race drew other candidates", ...
    pub change: &'static str,
    /// Where docs/semantics.md says what changed.
    pub rows: &'static str,
}

/// Whether the checkpoint `path` of `version`, for `request`, is [`Outdated`]: an iterated
/// F-race's or an evolution's, which drew other candidates, and any network design's, whose
/// scores were those of the networks' earlier ground inputs (E2). A PFSM's random search drew
/// and scored as it does.
pub fn outdated(path: &Path, version: u32, request: &Request) -> Option<Outdated> {
    if version >= OPTIMISERS_REVISED {
        return None;
    }
    let (change, rows) = match (request.optimizer, request.method.architecture()) {
        (Optimizer::Method, fsm_format::Architecture::Pfsm) => ("iterated F-race drew other candidates", "D12-D16"),
        (Optimizer::Method, fsm_format::Architecture::Network) => {
            ("evolution drew other candidates and its networks read the floor otherwise", "D8 and E2")
        }
        (Optimizer::Random, fsm_format::Architecture::Network) => ("networks read the floor otherwise", "E2"),
        (Optimizer::Random, fsm_format::Architecture::Pfsm) => return None,
    };
    Some(Outdated { path: path.to_path_buf(), version, change, rows })
}

/// The evaluations of a design, known from its checkpoint or run since, and the checkpoint they
/// are saved to.
pub(super) struct Journal {
    pub(super) path: PathBuf,
    request: Request,
    /// The scores of the checkpoint resumed from, by (candidate, run index).
    pub(super) known: HashMap<(u32, u32), f64>,
    /// The evaluations of this process, in the order they were run.
    pub(super) evaluations: Vec<(u32, u32, f64)>,
    last_save: Instant,
    /// Evaluations taken from `known` instead of simulated.
    pub(super) replayed: u64,
    /// Wall time of the processes before this one, and when this one opened the journal.
    pub(super) earlier: Duration,
    pub(super) opened: Instant,
    /// [`inputs_fingerprint`] of the request when the journal was opened, which every save
    /// records: the files the design runs on, not any later edit of them.
    fingerprint: u32,
}

impl Journal {
    pub(super) fn open(path: PathBuf, request: &Request, resume: bool) -> Result<Journal> {
        let mut journal = Journal {
            path,
            request: request.clone(),
            known: HashMap::new(),
            evaluations: Vec::new(),
            last_save: Instant::now(),
            replayed: 0,
            earlier: Duration::ZERO,
            opened: Instant::now(),
            fingerprint: inputs_fingerprint(request),
        };
        if resume {
            let Loaded { checkpoint: c, earlier, fingerprint, .. } = load_checkpoint(&journal.path)?;
            journal.earlier = earlier;
            if let Some(outdated) = outdated(&journal.path, c.version, &c.request) {
                return Err(outdated.into());
            }
            if !c.request.same_design(request) {
                bail!(
                    "checkpoint {} belongs to another design ({}), not this one ({}): remove it to start this \
                     design afresh",
                    journal.path.display(),
                    c.request.summary(),
                    request.summary()
                );
            }
            if fingerprint.is_some_and(|f| f != journal.fingerprint) {
                bail!(
                    "the mission `{}` or the model `{}` has changed since checkpoint {} was written: the \
                     resumed design would mix runs of both. Restore the file, or remove the checkpoint to \
                     start over",
                    request.mission,
                    request.model,
                    journal.path.display()
                );
            }
            journal.known = c.evaluations.iter().map(|&(a, b, s)| ((a, b), s)).collect();
        }
        Ok(journal)
    }

    /// Records the score of (candidate, run index) `key`, run by this process or spared.
    pub(super) fn record(&mut self, key: (u32, u32), score: f64) {
        self.evaluations.push((key.0, key.1, score));
        self.known.insert(key, score);
    }

    /// [`save`](Self::save)s if the last save is older than [`SAVE_EVERY`].
    pub(super) fn save_if_due(&mut self) -> Result<()> {
        if self.last_save.elapsed() > SAVE_EVERY { self.save() } else { Ok(()) }
    }

    pub(super) fn save(&mut self) -> Result<()> {
        // Everything known, replayed or new, so that a resumed design can be resumed again.
        let mut evaluations = self.evaluations.clone();
        let fresh: std::collections::HashSet<(u32, u32)> = evaluations.iter().map(|&(a, b, _)| (a, b)).collect();
        evaluations.extend(self.known.iter().filter(|(k, _)| !fresh.contains(k)).map(|(&(a, b), &s)| (a, b, s)));
        let mut body = postcard::to_allocvec(&Checkpoint {
            version: JOURNAL_VERSION,
            request: self.request.clone(),
            evaluations,
        })?;
        let wall_s = (self.earlier + self.opened.elapsed()).as_secs_f64();
        // Its directory's real path (no `..`, no link): a directory removed since cannot make
        // the same file look moved.
        let real_dir = std::fs::canonicalize(hal::host::directory_of(&self.path)).ok();
        let at = match (real_dir, self.path.file_name()) {
            (Some(dir), Some(name)) => dir.join(name),
            _ => std::path::absolute(&self.path).unwrap_or_else(|_| self.path.clone()),
        };
        body.extend_from_slice(&postcard::to_allocvec(&(wall_s, self.fingerprint, at.to_string_lossy()))?);
        write_atomic(&self.path, &framed(&body))?;
        self.last_save = Instant::now();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use fsm_format::Method;

    use super::*;
    use crate::optimise::design::read_checkpoint;

    /// A design of `stop` whose files are in the directory `place`.
    fn request_at(place: &str) -> Request {
        Request {
            mission: "stop".into(),
            method: Method::Gianduja,
            budget: 20_000,
            seed: 7,
            model: "design".into(),
            optimizer: Optimizer::Method,
            output: PathBuf::from(place).join("controller.gfsm"),
            log: Some(PathBuf::from(place).join("design.jsonl")),
        }
    }

    #[test]
    fn a_checkpoint_resumes_wherever_its_directory_went_but_not_for_another_design() {
        let dir = std::env::temp_dir().join(format!("gianduja-moved-checkpoint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let at = request_at;
        let path = dir.join("design.checkpoint");
        let mut journal = Journal::open(path.clone(), &at("/cluster/scratch/study"), false).unwrap();
        journal.evaluations.push((3, 0, 1234.5));
        journal.save().unwrap();
        let mut moved = Journal::open(path.clone(), &at("/home/me/study"), true).unwrap();
        assert_eq!(moved.known.get(&(3, 0)), Some(&1234.5));
        // The wall time adds up over the processes.
        moved.earlier = Duration::from_secs(600);
        moved.save().unwrap();
        let again = Journal::open(path.clone(), &at("/home/me/study"), true).unwrap();
        assert!(
            again.earlier >= Duration::from_secs(600) && again.earlier < Duration::from_secs(660),
            "{:?}",
            again.earlier
        );
        assert_eq!(again.request.output, PathBuf::from("/home/me/study/controller.gfsm"));
        let other = Request { seed: 8, ..at("/home/me/study") };
        let refused = Journal::open(path, &other, true).err().expect("another seed is another design");
        assert!(refused.to_string().contains("belongs to another design"), "{refused}");
        let text = refused.to_string();
        assert!(text.contains("seed 7") && text.contains("seed 8") && text.contains("remove it"), "{text}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_version_1_checkpoint_resumes_without_a_wall_time() {
        let dir = std::env::temp_dir().join(format!("gianduja-v1-checkpoint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // Random search: an iterated F-race's old checkpoints are refused (the next test).
        let request =
            Request { method: Method::Chocolate, optimizer: Optimizer::Random, ..request_at(dir.to_str().unwrap()) };
        let body =
            postcard::to_allocvec(&Checkpoint { version: 1, request: request.clone(), evaluations: vec![(1, 2, 3.0)] })
                .unwrap();
        let path = dir.join("old.checkpoint");
        std::fs::write(&path, framed(&body)).unwrap();
        let journal = Journal::open(path.clone(), &request, true).unwrap();
        assert_eq!((journal.known.get(&(1, 2)), journal.earlier), (Some(&3.0), Duration::ZERO));
        assert!(read_checkpoint(&path).unwrap().written_at.is_none(), "version 1 does not say");
        // Version 3: the wall time and the fingerprint, not where it was written.
        let mut body =
            postcard::to_allocvec(&Checkpoint { version: 3, request: request.clone(), evaluations: vec![(1, 2, 3.0)] })
                .unwrap();
        body.extend(postcard::to_allocvec(&(2.5f64, inputs_fingerprint(&request))).unwrap());
        std::fs::write(&path, framed(&body)).unwrap();
        let journal = Journal::open(path.clone(), &request, true).unwrap();
        assert_eq!(journal.earlier, Duration::from_secs_f64(2.5));
        assert!(read_checkpoint(&path).unwrap().written_at.is_none());
        // This build's version says where it was written.
        let mut journal = Journal::open(path.clone(), &request, true).unwrap();
        journal.save().unwrap();
        assert_eq!(read_checkpoint(&path).unwrap().written_at, Some(std::fs::canonicalize(&path).unwrap()));
        // A version this build does not know is refused by name.
        let body =
            postcard::to_allocvec(&Checkpoint { version: 9, request: request.clone(), evaluations: vec![] }).unwrap();
        std::fs::write(&path, framed(&body)).unwrap();
        let refused = Journal::open(path.clone(), &request, true).err().expect("version 9");
        assert!(refused.to_string().contains("version 9"), "{refused}");
        // What the CRC cannot vouch for: a budget the command line refuses (it was allocated
        // for), a score no simulation gives, one run with two scores.
        let too_big = Request { budget: 1_000_000_000_000_000_000, ..request.clone() };
        for (request, evaluations, needle) in [
            (too_big, vec![], "budget 1000000000000000000, expected 1 to 1000000000"),
            (request.clone(), vec![(1, 2, f64::NAN)], "candidate 1, run 2: score NaN"),
            (request.clone(), vec![(1, 2, 3.0), (1, 2, 4.0)], "recorded with two scores, 3 and 4"),
        ] {
            let body =
                postcard::to_allocvec(&Checkpoint { version: 1, request: request.clone(), evaluations }).unwrap();
            std::fs::write(&path, framed(&body)).unwrap();
            let refused = Journal::open(path.clone(), &request, true).err().expect(needle);
            assert!(refused.to_string().contains(needle), "{refused}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_checkpoint_of_an_optimiser_before_its_revision_is_refused() {
        let dir = std::env::temp_dir().join(format!("gianduja-race-revision-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("design.checkpoint");
        let write = |version: u32, request: &Request| {
            let mut body = postcard::to_allocvec(&Checkpoint {
                version,
                request: request.clone(),
                evaluations: vec![(1, 2, 3.0)],
            })
            .unwrap();
            body.extend(postcard::to_allocvec(&(2.5f64, inputs_fingerprint(request), "/x")).unwrap());
            std::fs::write(&path, framed(&body)).unwrap();
        };
        let raced = Request { method: Method::Gianduja, ..request_at(dir.to_str().unwrap()) };
        write(4, &raced);
        let refused = Journal::open(path.clone(), &raced, true).err().expect("version 4 of a race");
        let text = refused.to_string();
        assert!(text.contains("earlier build (journal version 4)") && text.contains("D12-D16"), "{text}");
        assert!(refused.downcast_ref::<Outdated>().is_some(), "each command says what to do about it");
        // Its file is left as it was, for the build that wrote it.
        assert!(read_checkpoint(&path).is_ok_and(|saved| saved.version == 4));
        // So is an evolution's (its mutation changed: D8), and a random search of networks (their
        // ground inputs changed: E2).
        let evolved = Request { method: Method::EvoCom, ..raced.clone() };
        let random_networks = Request { optimizer: Optimizer::Random, ..evolved.clone() };
        for (request, needle) in [(&evolved, "D8 and E2"), (&random_networks, "(docs/semantics.md, E2)")] {
            write(4, request);
            let refused = Journal::open(path.clone(), request, true).err().expect("version 4 of networks");
            assert!(refused.to_string().contains(needle), "{refused}");
        }
        // This version resumes; so does an older random search of PFSMs.
        write(OPTIMISERS_REVISED, &raced);
        assert_eq!(Journal::open(path.clone(), &raced, true).unwrap().known.get(&(1, 2)), Some(&3.0));
        let random = Request { optimizer: Optimizer::Random, ..raced.clone() };
        write(4, &random);
        assert!(Journal::open(path.clone(), &random, true).is_ok());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
