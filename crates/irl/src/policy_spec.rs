//! A fixed policy as a user names it, resolved to π over a product's rows: the uniform
//! policy, a deterministic policy attaining P_max or P_min (`solvers::reach`), or a given
//! `(S̄, A)` array. `ltl-irl evaluate --policy` and `export-drn --policy` name one by flag,
//! `ltl_irl.Task.evaluate(policy=…)` by string or array; a learned policy of θ is
//! [`crate::Learner::judged_policy`].

use crate::IrlError;
use crate::evaluate::{OverInitial, reachability};
use mdp::{MdpError, Product};
use solvers::reach::{Extremum, ReachOptions, Reachability};

/// A fixed policy.
#[derive(Clone, Debug, PartialEq)]
pub enum PolicySpec {
    /// π(s̄, a) = 1 / |A(s̄)|.
    Uniform,
    /// A deterministic policy attaining P_max, the best achievable satisfaction.
    Optimal,
    /// A deterministic policy attaining P_min, the worst.
    Pessimal,
    /// π(s̄, a) from a row-major `(S̄, A)` array over the product's states and actions
    /// (entries where an action is not enabled are ignored).
    Array {
        /// The entries, row by row.
        values: Vec<f64>,
        /// (rows, columns).
        shape: (usize, usize),
    },
}

impl PolicySpec {
    /// From `uniform`, `optimal` or `pessimal`; any other name is
    /// [`MdpError::Policy`].
    pub fn from_name(name: &str) -> Result<Self, IrlError> {
        match name {
            "uniform" => Ok(PolicySpec::Uniform),
            "optimal" => Ok(PolicySpec::Optimal),
            "pessimal" => Ok(PolicySpec::Pessimal),
            _ => Err(MdpError::Policy(format!(
                "`{name}` is not a policy: use \"uniform\", \"optimal\", \"pessimal\" or an \
                 (S̄, A) array"
            ))
            .into()),
        }
    }

    /// `uniform`, `optimal`, `pessimal` or `array`.
    pub fn name(&self) -> &'static str {
        match self {
            PolicySpec::Uniform => "uniform",
            PolicySpec::Optimal => "optimal",
            PolicySpec::Pessimal => "pessimal",
            PolicySpec::Array { .. } => "array",
        }
    }

    /// The extremum the policy attains, if any.
    pub fn extremum(&self) -> Option<Extremum> {
        match self {
            PolicySpec::Optimal => Some(Extremum::Max),
            PolicySpec::Pessimal => Some(Extremum::Min),
            PolicySpec::Uniform | PolicySpec::Array { .. } => None,
        }
    }

    /// π per row of `product`; P_max and P_min are found with `reach`. An array of another
    /// shape than (S̄, A) is [`MdpError::Policy`].
    pub fn policy(&self, product: &Product, reach: &ReachOptions) -> Result<Vec<f64>, IrlError> {
        let pm = product.mdp();
        match (self, self.extremum()) {
            (_, Some(extremum)) => Ok(reachability(product, extremum, reach)?.policy),
            (PolicySpec::Array { values, shape: (r, c) }, None) => {
                if (*r, *c) != (pm.n_states(), pm.n_actions()) || values.len() != r * c {
                    return Err(MdpError::Policy(format!(
                        "shape ({r}, {c}) for a product of {} states and {} actions; give an \
                         (S̄, A) array",
                        pm.n_states(),
                        pm.n_actions()
                    ))
                    .into());
                }
                Ok((0..pm.n_rows())
                    .map(|row| values[pm.row_state(row) * c + pm.row_action(row).idx()])
                    .collect())
            }
            _ => Ok(mdp::drn::uniform_policy(product)),
        }
    }
}

/// P_max or P_min over a product, with its summary over the initial states: what
/// `ltl-irl evaluate --policy optimal|pessimal` prints and `ltl_irl.Task.evaluate` returns
/// (the attaining deterministic policy's ȳ is the extremum itself, found by interval
/// iteration; its ȳ system may be singular: zero-probability actions).
#[derive(Clone, Debug)]
pub struct ExtremumEvaluation {
    /// The values, bounds and attaining policy.
    pub best: Reachability,
    /// The product's initial states S̄_I.
    pub initial: Vec<usize>,
    /// The values over S̄_I.
    pub over_initial: OverInitial,
}

/// P_max or P_min on `product` with `reach`, summarised over its initial states.
pub fn evaluate_extremum(
    product: &Product,
    extremum: Extremum,
    reach: &ReachOptions,
) -> Result<ExtremumEvaluation, IrlError> {
    let best = reachability(product, extremum, reach)?;
    let initial: Vec<usize> = product.mdp().initial().collect();
    let over_initial = OverInitial::of(&best.value, &initial);
    Ok(ExtremumEvaluation { best, initial, over_initial })
}

#[cfg(test)]
mod tests {
    use super::{PolicySpec, evaluate_extremum};
    use solvers::reach::{Extremum, ReachOptions};

    #[test]
    fn each_spec_resolves_to_a_policy_of_the_paper_product() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/paper/task.ron");
        let task = crate::Task::load(path).unwrap();
        let product = task.product(&task.dfa_budget).unwrap();
        let pm = product.mdp();
        let reach = ReachOptions::default();
        let uniform = PolicySpec::Uniform.policy(&product, &reach).unwrap();
        assert_eq!(uniform, mdp::drn::uniform_policy(&product));
        // The uniform policy as an array: 1/|A(s̄)| where enabled, anything elsewhere.
        let (n, k) = (pm.n_states(), pm.n_actions());
        let mut values = vec![7.0; n * k];
        for r in 0..pm.n_rows() {
            values[pm.row_state(r) * k + pm.row_action(r).idx()] = uniform[r];
        }
        let array = PolicySpec::Array { values: values.clone(), shape: (n, k) };
        assert_eq!(array.policy(&product, &reach).unwrap(), uniform);
        let wrong = PolicySpec::Array { values, shape: (k, n) };
        let e = wrong.policy(&product, &reach).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("policy: shape ({k}, {n}) for a product of {n} states")),
            "{e}"
        );
        for (spec, extremum) in
            [(PolicySpec::Optimal, Extremum::Max), (PolicySpec::Pessimal, Extremum::Min)]
        {
            let pi = spec.policy(&product, &reach).unwrap();
            let e = evaluate_extremum(&product, extremum, &reach).unwrap();
            assert_eq!(pi, e.best.policy);
            assert_eq!(e.initial, pm.initial().collect::<Vec<_>>());
            assert!((0.0..=1.0).contains(&e.over_initial.min));
        }
    }

    #[test]
    fn policy_names_parse_and_say_what_to_use() {
        for (name, want) in [
            ("uniform", Some(PolicySpec::Uniform)),
            ("optimal", Some(PolicySpec::Optimal)),
            ("pessimal", Some(PolicySpec::Pessimal)),
            ("greedy", None),
            ("Uniform", None),
        ] {
            match (PolicySpec::from_name(name), want) {
                (Ok(got), Some(want)) => {
                    assert_eq!(got, want);
                    assert_eq!(got.name(), name);
                }
                (Err(e), None) => assert_eq!(
                    e.to_string(),
                    format!(
                        "policy: `{name}` is not a policy: use \"uniform\", \"optimal\", \
                         \"pessimal\" or an (S̄, A) array"
                    )
                ),
                (got, want) => panic!("{name}: {got:?}, want {want:?}"),
            }
        }
    }
}
