//! The paper's own designs: the PFSM controllers behind the results of Hasselmann & Birattari
//! (2020), as published in the public repository KenN7/robots-thesis (`data/paper-designs.txt`
//! says which files and why). They serve as a reference group in reports and as realistic
//! controllers for benchmarks and checks.

use anyhow::{Context, Result, bail};
use fsm_format::{Controller, Method, automode};

/// The data file: `[mission method]` groups of AutoMoDe strings, `#` comments.
pub const TEXT: &str = include_str!("../../data/paper-designs.txt");

/// One design of the paper.
#[derive(Debug, Clone)]
pub struct PaperDesign {
    /// The mission it was designed for (a built-in mission name).
    pub mission: String,
    /// Its method.
    pub method: Method,
    /// Its place in its group, from 0.
    pub index: usize,
    /// The controller.
    pub controller: Controller,
}

/// Every design of the data file, in file order.
pub fn designs() -> Result<Vec<PaperDesign>> {
    let mut out = Vec::new();
    let mut group: Option<(String, Method, usize)> = None;
    for (n, line) in TEXT.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if let Some(header) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            let mut words = header.split_whitespace();
            let (Some(mission), Some(method), None) = (words.next(), words.next(), words.next()) else {
                bail!("paper designs, line {}: expected `[MISSION METHOD]`, found `{line}`", n + 1);
            };
            let method: Method = method.parse().with_context(|| format!("paper designs, line {}", n + 1))?;
            group = Some((mission.to_string(), method, 0));
            continue;
        }
        let Some((mission, method, index)) = &mut group else {
            bail!("paper designs, line {}: a controller before any `[MISSION METHOD]` group", n + 1);
        };
        let controller = automode::parse(*method, line, automode::Options::default())
            .with_context(|| format!("paper designs, line {}", n + 1))?
            .controller;
        out.push(PaperDesign { mission: mission.clone(), method: *method, index: *index, controller });
        *index += 1;
    }
    Ok(out)
}

/// The designs of `method` for `mission`.
pub fn of(mission: &str, method: Method) -> Result<Vec<PaperDesign>> {
    Ok(designs()?.into_iter().filter(|d| d.mission == mission && d.method == method).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_group_has_the_papers_fourteen_designs() {
        let all = designs().unwrap();
        assert_eq!(all.len(), 21 * 14);
        for mission in ["aggregation", "stop", "decision"] {
            for method in [Method::Chocolate, Method::Gianduja, Method::GiandujaE] {
                assert_eq!(of(mission, method).unwrap().len(), 14, "{mission} {method:?}");
            }
        }
        for mission in ["beacon-aggregation", "beacon-stop", "beacon-decision"] {
            for method in [Method::Gianduja2, Method::Gianduja2E, Method::Gianduja3, Method::Gianduja3E] {
                assert_eq!(of(mission, method).unwrap().len(), 14, "{mission} {method:?}");
            }
        }
    }
}
