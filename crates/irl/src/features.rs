//! Reward features F (paper Sec. 3, Table 1) and the automatic features of the DFA.
//!
//! Every feature is a function of a row (s̄, a) of the MDP it is built on. Features are
//! chosen by name; each name appears next to its weight in every output.
//!
//! | name | meaning |
//! |---|---|
//! | `f1_demo` | 1 on the demonstrated pairs (of h(D) in the product, of D in M) |
//! | `f2_accept` | probability that taking a at s̄ enters an accepting DFA state (q_t) |
//! | `f3_progress` | probability of progress into an intermediate DFA state (see below) |
//! | `f4_red` | minus the probability of entering a cell labelled `r` |
//! | `f5_step` | −1 at every non-final state (every row: final states have none) |
//! | `f2_yellow`, `f3_green` | Case 1: probability of entering a `y` cell / a `g1` or `g2` cell |
//! | `enter:AP[|AP…]` | probability that the next state carries one of the APs |
//! | `avoid:AP[|AP…]` | minus that probability |
//! | `auto_accept`, `auto_progress`, `auto_trap` | the automatic rule, one per class of DFA transition |
//! | `auto_edges` | one feature per DFA edge q → q' with q ≠ q' (expands to the names `edge_qI_qJ`) |
//! | `edge_qI_qJ` | one DFA edge: the probability that the step takes q_I → q_J (I ≠ J) |
//!
//! f3 (paper notes, "Table 1 feature f3"): Table 1 says "probability to reach q_2, q_3 for
//! the first time", which does not match Table 2's numbering. This project reads it as the
//! probability that the step enters a different intermediate DFA state (not accepting,
//! not the trap), i.e. progress.
//!
//! The automatic rule (paper notes, "The automated feature procedure"): a DFA transition
//! q → q' (q ≠ q') is *accepting* when q' ∈ Q_F, *trap* when q' is the rejecting trap,
//! and *progress* when q' is neither and is closer to acceptance
//! (`distance_to_accepting(q') < distance_to_accepting(q)`); each class gives the feature
//! "probability that taking a at s̄ makes a transition of that class".

use crate::IrlError;
use mdp::{Mdp, Product};
use solvers::Features;
use std::collections::BTreeSet;

/// Table 1's features (Cases 2 and 3).
pub const TABLE1: [&str; 5] = ["f1_demo", "f2_accept", "f3_progress", "f4_red", "f5_step"];

/// Case 1's features: f2 and f3 replaced by entering a yellow and a green cell.
pub const CASE1: [&str; 5] = ["f1_demo", "f2_yellow", "f3_green", "f4_red", "f5_step"];

/// What a feature needs to be evaluated: the MDP, its product structure if any, and the
/// demonstrated rows.
pub struct FeatureContext<'a> {
    /// The MDP the rows belong to (the product's MDP, or the plain M).
    pub mdp: &'a Mdp,
    /// The product, when the MDP is one (DFA features need it).
    pub product: Option<&'a Product>,
    /// Rows demonstrated at least once.
    pub demonstrated: &'a BTreeSet<usize>,
}

/// The probability that row `r` moves to a state where `pred` holds.
fn prob_where(mdp: &Mdp, r: usize, pred: impl Fn(usize) -> bool) -> f64 {
    let (t, p) = mdp.transitions(r);
    t.iter().zip(p).filter(|(s2, _)| pred(**s2 as usize)).map(|(_, pr)| pr).sum()
}

/// The class of a DFA transition q → q' under the automatic rule.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum TransitionClass {
    /// q' ∈ Q_F.
    Accept,
    /// q' is intermediate and closer to acceptance.
    Progress,
    /// q' is the rejecting trap.
    Trap,
}

/// The class of the DFA transition q → q' (None for self-loops and other moves).
pub fn classify(dfa: &ltl::Dfa, q: ltl::DfaState, q2: ltl::DfaState) -> Option<TransitionClass> {
    if q == q2 {
        return None;
    }
    if dfa.is_accepting(q2) {
        return Some(TransitionClass::Accept);
    }
    if dfa.is_trap(q2) {
        return Some(TransitionClass::Trap);
    }
    match (dfa.distance_to_accepting(q), dfa.distance_to_accepting(q2)) {
        (Some(d), Some(d2)) if d2 < d => Some(TransitionClass::Progress),
        _ => None,
    }
}

fn aps_of(spec: &str) -> Vec<&str> {
    spec.split('|').map(str::trim).collect()
}

/// A column of the feature matrix: its name, its value per row, and whether the name was
/// written (false) or made by the expansion of `auto_edges` (true).
type Column = (String, Vec<f64>, bool);

/// The edge q_I → q_J of a name `edge_qI_qJ`.
fn edge_of_name(name: &str) -> Option<(u32, u32)> {
    let (from, to) = name.strip_prefix("edge_q")?.split_once("_q")?;
    let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    (digits(from) && digits(to)).then_some(())?;
    Some((from.parse().ok()?, to.parse().ok()?))
}

/// Builds the named features on `ctx`. `auto_edges` expands to one column per DFA edge.
pub fn build(names: &[String], ctx: &FeatureContext<'_>) -> Result<Features, IrlError> {
    let mdp = ctx.mdp;
    let mut columns: Vec<Column> = Vec::new();
    let need_product = |name: &str| -> Result<&Product, IrlError> {
        ctx.product.ok_or_else(|| IrlError::Feature {
            name: name.to_string(),
            message: "needs the product with the DFA (it is a Case 2/3 feature)".into(),
        })
    };
    let check_aps = |name: &str, aps: &[&str]| -> Result<(), IrlError> {
        for ap in aps {
            if !mdp.aps().iter().any(|a| a == ap) {
                return Err(IrlError::Feature {
                    name: name.to_string(),
                    message: format!(
                        "the model has no atomic proposition '{ap}' (it has: {})",
                        mdp.aps().join(", ")
                    ),
                });
            }
        }
        Ok(())
    };
    let enter = |aps: &[&str], sign: f64| -> Vec<f64> {
        (0..mdp.n_rows())
            .map(|r| sign * prob_where(mdp, r, |s2| aps.iter().any(|ap| mdp.has_label(s2, ap))))
            .collect()
    };
    let class_col = |product: &Product, class: TransitionClass, sign: f64| -> Vec<f64> {
        let dfa = product.dfa();
        (0..mdp.n_rows())
            .map(|r| {
                let q = product.origin(mdp.row_state(r)).1;
                sign * prob_where(mdp, r, |s2| {
                    classify(dfa, q, product.origin(s2).1) == Some(class)
                })
            })
            .collect()
    };
    for name in names {
        let n = name.as_str();
        match n {
            "f1_demo" | "demo" => {
                if ctx.demonstrated.is_empty() {
                    return Err(IrlError::Feature {
                        name: name.clone(),
                        message: "is 1 on the demonstrated pairs, and the task has no \
                                  demonstrations: drop it or give the task demonstrations"
                            .into(),
                    });
                }
                columns.push((
                    name.clone(),
                    (0..mdp.n_rows())
                        .map(|r| f64::from(u8::from(ctx.demonstrated.contains(&r))))
                        .collect(),
                    false,
                ));
            }
            "f2_accept" | "auto_accept" => {
                let p = need_product(n)?;
                columns.push((name.clone(), class_col(p, TransitionClass::Accept, 1.0), false));
            }
            "f3_progress" | "auto_progress" => {
                let p = need_product(n)?;
                columns.push((name.clone(), class_col(p, TransitionClass::Progress, 1.0), false));
            }
            "auto_trap" => {
                let p = need_product(n)?;
                columns.push((name.clone(), class_col(p, TransitionClass::Trap, -1.0), false));
            }
            "f4_red" => {
                check_aps(n, &["r"])?;
                columns.push((name.clone(), enter(&["r"], -1.0), false));
            }
            "f2_yellow" => {
                check_aps(n, &["y"])?;
                columns.push((name.clone(), enter(&["y"], 1.0), false));
            }
            "f3_green" => {
                check_aps(n, &["g1", "g2"])?;
                columns.push((name.clone(), enter(&["g1", "g2"], 1.0), false));
            }
            "f5_step" | "step" => {
                columns.push((name.clone(), vec![-1.0; mdp.n_rows()], false));
            }
            "auto_edges" => columns
                .extend(edge_columns(mdp, need_product(n)?).into_iter().map(|(e, c)| (e, c, true))),
            _ => {
                if let Some(edge) = edge_of_name(n) {
                    let column = edge_column(mdp, need_product(n)?, name, edge)?;
                    columns.push((name.clone(), column, false));
                } else if let Some(spec) = n.strip_prefix("enter:") {
                    let aps = aps_of(spec);
                    check_aps(n, &aps)?;
                    columns.push((name.clone(), enter(&aps, 1.0), false));
                } else if let Some(spec) = n.strip_prefix("avoid:") {
                    let aps = aps_of(spec);
                    check_aps(n, &aps)?;
                    columns.push((name.clone(), enter(&aps, -1.0), false));
                } else {
                    return Err(IrlError::Feature {
                        name: name.clone(),
                        message: format!(
                            "unknown feature; known: {}, {}, f2_yellow, f3_green, enter:AP, \
                             avoid:AP, auto_accept, auto_progress, auto_trap, auto_edges, \
                             edge_qI_qJ",
                            TABLE1.join(", "),
                            "demo, step"
                        ),
                    });
                }
            }
        }
    }
    assemble(mdp, columns)
}

/// The column of the feature `name` = `edge_qI_qJ` (the DFA edge `(I, J)`): that of
/// [`edge_columns`], or an error that lists the edges there are.
fn edge_column(
    mdp: &Mdp,
    p: &Product,
    name: &str,
    (from, to): (u32, u32),
) -> Result<Vec<f64>, IrlError> {
    let mut edges = edge_columns(mdp, p);
    let Some(k) = edges.iter().position(|e| e.0 == format!("edge_q{from}_q{to}")) else {
        let names: Vec<String> = edges.iter().map(|e| e.0.clone()).collect();
        return Err(IrlError::Feature {
            name: name.to_string(),
            message: format!(
                "the DFA has no edge q{from} → q{to} between two states; its edges are {}",
                if names.is_empty() { "none".into() } else { names.join(", ") }
            ),
        });
    };
    Ok(edges.swap_remove(k).1)
}

/// `auto_edges`: one column per DFA edge q → q′ with q ≠ q′ of the product `p` (whose MDP
/// is `mdp`), the probability that a row of a product state with DFA state q takes it.
fn edge_columns(mdp: &Mdp, p: &Product) -> Vec<(String, Vec<f64>)> {
    let mut edges: BTreeSet<(u32, u32)> = BTreeSet::new();
    for (from, to, _) in p.dfa().edges() {
        if from != to {
            edges.insert((from.0, to.0));
        }
    }
    let column = |from: u32, to: u32| -> Vec<f64> {
        (0..mdp.n_rows())
            .map(|r| {
                let q = p.origin(mdp.row_state(r)).1;
                if q.0 != from {
                    return 0.0;
                }
                prob_where(mdp, r, |s2| p.origin(s2).1.0 == to)
            })
            .collect()
    };
    edges.into_iter().map(|(from, to)| (format!("edge_q{from}_q{to}"), column(from, to))).collect()
}

/// The sparse feature matrix of named dense columns, refusing two equal columns.
fn assemble(mdp: &Mdp, columns: Vec<Column>) -> Result<Features, IrlError> {
    // Two equal columns (an alias listed twice, or two names for one quantity on this
    // model) leave θ unidentifiable: refuse them.
    for (i, (name, col, expanded)) in columns.iter().enumerate() {
        let Some((other, _, other_expanded)) = columns[..i].iter().find(|(_, c, _)| c == col)
        else {
            continue;
        };
        if *expanded || *other_expanded {
            // A name the user did not write: say which names to write instead (the
            // features without the repeats, each edge by its accepted name).
            let mut keep: Vec<&str> = Vec::new();
            for (k, (n, c, _)) in columns.iter().enumerate() {
                if !columns[..k].iter().any(|(_, c2, _)| c2 == c) {
                    keep.push(n);
                }
            }
            return Err(IrlError::Feature {
                name: "auto_edges".into(),
                message: format!(
                    "gives {name} the same column as {other} on this model; list the features \
                     by name instead of auto_edges, without the repeats: {}",
                    keep.join(",")
                ),
            });
        }
        return Err(IrlError::Feature {
            name: name.clone(),
            message: if other == name {
                "listed twice: each feature may appear once".into()
            } else {
                format!("is the same column as '{other}' on this model: keep one of them")
            },
        });
    }
    let names: Vec<String> = columns.iter().map(|c| c.0.clone()).collect();
    let rows = (0..mdp.n_rows()).map(|r| {
        columns
            .iter()
            .enumerate()
            .filter(|(_, c)| c.1[r] != 0.0)
            .map(|(j, c)| (j, c.1[r]))
            .collect()
    });
    Ok(Features::from_rows(names, rows)?)
}
