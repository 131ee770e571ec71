//! Export of a [`Dfa`]: merged edges with simplified guards, HOA v1, DOT and JSON.
//!
//! With the full alphabet, the guards out of one state are disjoint and cover every
//! valuation of the APs. With a restricted alphabet, valuations outside it are
//! don't-cares for [`Dfa::edges`], DOT and JSON (guards are disjoint and complete on the
//! given letters, and may overlap elsewhere); HOA output uses exact guards instead (each
//! edge holds exactly its letters), so it stays deterministic, and it does not claim
//! `complete`.
//!
//! A DFA of finite traces ([`Semantics::Finite`]) says so in each format: JSON has
//! `"semantics": "ltlf"` (co-safe automata have no such field, so their bytes are as
//! before), HOA a header `ltl-irl-semantics: ltlf` and a comment (its `{0}` marks are
//! the final states of a finite-word automaton, not Büchi acceptance; HOA has no
//! acceptance condition for finite words), DOT a comment.

use crate::dfa::{Dfa, DfaState, Semantics};
use crate::guard::{Cube, MAX_ISOP_VARS, cover, show, show_hoa};
use std::collections::HashMap;
use std::fmt::Write;

/// The outgoing edges of one state: (target, cover).
type Row = Vec<(u32, Vec<Cube>)>;

impl Dfa {
    fn letter_bits(&self, l: usize) -> u64 {
        match &self.letters {
            None => l as u64,
            Some(ls) => ls[l].0,
        }
    }

    /// Targets of `q` in order of first letter, with their covers; `exact` disables
    /// don't-cares outside a restricted alphabet.
    fn row_covers(&self, q: usize, exact: bool) -> Row {
        let m = self.n_letters();
        let row = &self.delta[q * m..(q + 1) * m];
        let mut targets: Vec<u32> = Vec::new();
        for &s in row {
            if !targets.contains(&s) {
                targets.push(s);
            }
        }
        let n = self.aps.len();
        let vars: Vec<usize> = match (&self.letters, exact) {
            (None, _) => (0..n).filter(|&i| (0..m).any(|l| row[l] != row[l ^ (1 << i)])).collect(),
            (Some(_), true) => (0..n).collect(),
            (Some(ls), false) => {
                let all = ls.iter().fold(0u64, |a, l| a | l.0);
                let common = ls.iter().fold(u64::MAX, |a, l| a & l.0);
                let mut vars: Vec<usize> =
                    (0..n).filter(|&i| (all ^ common) >> i & 1 == 1).collect();
                // Greedily drop variables the row does not need to tell its letters apart.
                let mut i = 0;
                while i < vars.len() {
                    let mask: u64 = vars
                        .iter()
                        .enumerate()
                        .filter(|&(j, _)| j != i)
                        .fold(0, |a, (_, &v)| a | 1 << v);
                    let mut seen: HashMap<u64, u32> = HashMap::new();
                    let ok =
                        ls.iter().zip(row).all(|(l, &s)| *seen.entry(l.0 & mask).or_insert(s) == s);
                    if ok {
                        vars.remove(i);
                    } else {
                        i += 1;
                    }
                }
                vars
            }
        };
        let k = vars.len();
        let project = |bits: u64| -> usize {
            vars.iter().enumerate().fold(0, |c, (j, &v)| c | (((bits >> v) & 1) as usize) << j)
        };
        if k > MAX_ISOP_VARS {
            // Sums of minterms over `vars`, one per letter.
            return targets
                .iter()
                .map(|&t| {
                    let cubes = (0..m)
                        .filter(|&l| row[l] == t)
                        .map(|l| {
                            let b = self.letter_bits(l);
                            vars.iter().map(|&v| (v, (b >> v) & 1 == 1)).collect()
                        })
                        .collect();
                    (t, cubes)
                })
                .collect();
        }
        // tt[c]: the target of valuation c of `vars`, None for a don't-care.
        let mut tt: Vec<Option<u32>> = vec![None; 1 << k];
        for l in 0..m {
            tt[project(self.letter_bits(l))] = Some(row[l]);
        }
        targets
            .iter()
            .map(|&t| {
                let on: Vec<bool> = tt.iter().map(|&x| x == Some(t)).collect();
                let upper: Vec<bool> = tt.iter().map(|&x| x == Some(t) || x.is_none()).collect();
                (t, cover(&vars, &on, &upper))
            })
            .collect()
    }

    /// The edges, merged per (from, to) pair with simplified guards (syntax `!`, `&`, `|`,
    /// parentheses, AP names quoted with `"` where not identifiers, `true`), ordered by
    /// source state and then by the first letter leading to the target.
    pub fn edges(&self) -> Vec<(DfaState, DfaState, String)> {
        let mut out = Vec::new();
        for q in 0..self.n_states() {
            for (t, cubes) in self.row_covers(q, false) {
                out.push((DfaState(q as u32), DfaState(t), show(&cubes, &self.aps)));
            }
        }
        out
    }

    /// The automaton as JSON:
    /// `{"aps": [...], "states": n, "initial": 0, "accepting": [...], "rejecting": [...],
    /// "edges": [{"from": q, "to": q', "guard": "a & !b"}, ...]}`; `rejecting` lists the
    /// trap (empty when there is none). A DFA of [`Semantics::Finite`] also has
    /// `"semantics": "ltlf"` (a trace is accepted when it ends in an accepting state);
    /// without the field the automaton is co-safe (accepting states absorbing).
    pub fn to_json(&self) -> serde_json::Value {
        let edges: Vec<serde_json::Value> = self
            .edges()
            .into_iter()
            .map(|(f, t, g)| serde_json::json!({"from": f.0, "to": t.0, "guard": g}))
            .collect();
        let accepting: Vec<usize> = (0..self.n_states()).filter(|&q| self.accepting[q]).collect();
        let rejecting: Vec<u32> = self.trap.into_iter().collect();
        let mut j = serde_json::json!({
            "aps": self.aps,
            "states": self.n_states(),
            "initial": self.initial,
            "accepting": accepting,
            "rejecting": rejecting,
            "edges": edges,
        });
        if self.semantics == Semantics::Finite {
            j["semantics"] = self.semantics.name().into();
        }
        j
    }

    /// The automaton in HOA v1 with state-based Büchi acceptance: accepting states carry
    /// `{0}` and a `[t]` self-loop, labels use AP indices (`[0&!1]`), states are named by
    /// their obligations. Properties `deterministic complete terminal` (without `complete`
    /// for a restricted alphabet, whose exact guards leave the other valuations undefined).
    ///
    /// A DFA of [`Semantics::Finite`] is written the same way but read as an automaton of
    /// finite words: its `{0}` states are final (a
    /// non-empty word is accepted when its run ends in one), not Büchi states. It says so
    /// in the header `ltl-irl-semantics: ltlf` (a lowercase header, which HOA lets a tool
    /// that does not know it ignore) and a comment; it has no `[t]` self-loop on accepting
    /// states and no `terminal` property.
    pub fn to_hoa(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "HOA: v1");
        let _ = writeln!(s, "States: {}", self.n_states());
        let _ = writeln!(s, "Start: {}", self.initial);
        let _ = write!(s, "AP: {}", self.aps.len());
        for a in &self.aps {
            let _ = write!(s, " \"{}\"", escape(a));
        }
        s.push('\n');
        let _ = writeln!(s, "acc-name: Buchi");
        let _ = writeln!(s, "Acceptance: 1 Inf(0)");
        let complete = if self.letters.is_none() { " complete" } else { "" };
        let finite = self.semantics == Semantics::Finite;
        let terminal = if finite { "" } else { " terminal" };
        let _ = writeln!(
            s,
            "properties: trans-labels explicit-labels state-acc deterministic{complete}{terminal}"
        );
        if finite {
            let _ = writeln!(s, "ltl-irl-semantics: ltlf");
            let _ = writeln!(
                s,
                "/* finite words (LTLf): a non-empty word is accepted when its run ends in a \
                 state marked {{0}}; the marks are final states, not Buchi acceptance */"
            );
        }
        if let Some(ls) = &self.letters {
            let _ = writeln!(
                s,
                "/* restricted to {} letters; other valuations have no transition */",
                ls.len()
            );
        }
        let _ = writeln!(s, "--BODY--");
        for q in 0..self.n_states() {
            let acc = if self.accepting[q] { " {0}" } else { "" };
            let _ = writeln!(s, "State: {q} \"{}\"{acc}", escape(&self.state_names[q]));
            for (t, cubes) in self.row_covers(q, true) {
                let _ = writeln!(s, "[{}] {t}", show_hoa(&cubes));
            }
        }
        let _ = writeln!(s, "--END--");
        s
    }

    /// The automaton in Graphviz DOT: circles labelled with the state number and its
    /// obligation, accepting states double circles, the trap grey, edges labelled with
    /// their guards.
    pub fn to_dot(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "digraph dfa {{");
        if self.semantics == Semantics::Finite {
            let _ = writeln!(
                s,
                "  // finite traces (LTLf): a trace is accepted when it ends in a double circle"
            );
        }
        let _ = writeln!(s, "  rankdir=LR;");
        let _ = writeln!(s, "  node [shape=circle];");
        let _ = writeln!(s, "  init [shape=point, label=\"\"];");
        let _ = writeln!(s, "  init -> {};", self.initial);
        for q in 0..self.n_states() {
            let extra = if self.accepting[q] {
                ", shape=doublecircle"
            } else if self.trap == Some(q as u32) {
                ", style=filled, fillcolor=lightgrey"
            } else {
                ""
            };
            let _ = writeln!(s, "  {q} [label=\"{q}\\n{}\"{extra}];", escape(&self.state_names[q]));
        }
        for (f, t, g) in self.edges() {
            let _ = writeln!(s, "  {} -> {} [label=\"{}\"];", f.0, t.0, escape(&g));
        }
        let _ = writeln!(s, "}}");
        s
    }
}

/// Escapes `\` and `"` for a double-quoted HOA or DOT string.
fn escape(x: &str) -> String {
    x.replace('\\', "\\\\").replace('"', "\\\"")
}
