//! The runs of one demonstration set: the first version's (the paper's three cases under
//! each procedure), MaxEnt's, and their ids. The variants' are in [`super::variants`].

use super::{Config, DemoSet, World};
use crate::study::{Procedure, Spec};
use irl::{Case, PolicyModel};

/// (case, μ) of the runs of one set: Cases 1 and 2 (μ unused), Case 3 at each μ.
pub(crate) fn cases(cfg: &Config) -> Vec<(Case, Option<f64>)> {
    let mut v = vec![(Case::One, None), (Case::Two, None)];
    v.extend(cfg.mus.iter().map(|&mu| (Case::Three, Some(mu))));
    v
}

/// (case, μ) of the MaxEnt runs of one set: Case 2, and Case 3 at each μ (none without
/// `cfg.maxent`).
pub(crate) fn maxent_cases(cfg: &Config) -> Vec<(Case, Option<f64>)> {
    if !cfg.maxent {
        return Vec::new();
    }
    let mut v = vec![(Case::Two, None)];
    v.extend(cfg.mus.iter().map(|&mu| (Case::Three, Some(mu))));
    v
}

/// The id of a run under the MaxEnt model: [`run_id`]'s with `-maxent`.
pub(crate) fn maxent_run_id(set: &DemoSet, case: u8, procedure: &str, mu: f64) -> String {
    format!("{}-maxent", run_id(set, case, procedure, mu))
}

/// The id of a run.
pub(crate) fn run_id(set: &DemoSet, case: u8, procedure: &str, mu: f64) -> String {
    if case == 3 {
        format!("{}-case3-{procedure}-mu{mu}", set.id())
    } else {
        format!("{}-case{case}-{procedure}", set.id())
    }
}

/// The first version's runs of `set` (paper's world: every case under every procedure, and
/// the paper's gradient at one count; other worlds: Cases 2 and 3, the paper's (Stop, Σ ȳ),
/// under the world's procedures, no Case 1, whose features name the paper's cells).
pub(crate) fn base_specs(set: &DemoSet, cfg: &Config) -> Vec<Spec> {
    let mut out = Vec::new();
    for (case, mu) in cases(cfg) {
        let procedures = match set.world {
            World::Paper => {
                let mut p = vec![Procedure::Exact, Procedure::Converged];
                if set.count == cfg.paper_gradient_count {
                    p.insert(0, Procedure::Paper);
                }
                p
            }
            _ if case == Case::One => continue,
            w => w.procedures(cfg),
        };
        for p in procedures {
            let id = run_id(set, case.number(), p.key(), mu.unwrap_or(0.0));
            out.push(Spec { mu, ..Spec::new(id, case, p) });
        }
    }
    out
}

/// The MaxEnt runs of `set`: Case 2 and Case 3 at each μ, converged.
pub(crate) fn maxent_specs(set: &DemoSet, cfg: &Config) -> Vec<Spec> {
    maxent_cases(cfg)
        .into_iter()
        .map(|(case, mu)| {
            let p = Procedure::Converged;
            let id = maxent_run_id(set, case.number(), p.key(), mu.unwrap_or(0.0));
            Spec { mu, policy_model: Some(PolicyModel::MaxEnt), ..Spec::new(id, case, p) }
        })
        .collect()
}
