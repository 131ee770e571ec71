//! Reading PRISM's explicit model files, as `prism m.prism -exportmodel m.tra,lab,sta`
//! writes them (PRISM manual, appendix "Explicit Model Files").
//!
//! ```text
//! m.tra (MDP)          m.tra (DTMC)     m.lab                          m.sta
//! 3 4 5                3 4              0="init" 1="deadlock" 2="goal"  (s,d)
//! 0 0 1 0.5 a          0 1 0.5          0: 0                           0:(0,0)
//! 0 0 2 0.5 a          0 2 0.5          2: 2                           1:(1,0)
//! 0 1 0 1 b            1 1 1                                           2:(2,1)
//! 1 0 1 1              2 2 1
//! 2 0 2 1
//! ```
//!
//! * `.tra`: the first line is `states transitions` (a DTMC) or `states choices
//!   transitions` (an MDP); then one transition per line, `source target probability`
//!   or `source choice target probability [action]`. The counts are checked (a file
//!   with fewer lines is truncated).
//! * `.lab`: the first line declares the labels, `index="name"` separated by spaces; then
//!   `state: index index …`. `init` marks the initial states (without it, state 0 is
//!   initial, as in PRISM).
//! * `.sta` (optional): the first line `(v1,…,vn)` names the variables, then
//!   `state:(x1,…,xn)`; the state is named `v1=x1,…,vn=xn`. Without it, by its index.

use super::{
    ImportedChoice, ImportedModel, ImportedState, at_line, parse_probability, parse_state,
};
use crate::MdpError;
use std::collections::BTreeMap;
use std::path::Path;

/// A choice of a `.tra` file: its action, the line it starts on, its targets.
type ChoiceLines = (Option<String>, usize, Vec<(usize, f64, usize)>);

/// Read PRISM's `.tra`, `.lab` and (optional) `.sta` files.
pub fn load_prism(tra: &Path, lab: &Path, sta: Option<&Path>) -> Result<ImportedModel, MdpError> {
    let tra_text = super::read(tra)?;
    let lab_text = super::read(lab)?;
    let sta_text = match sta {
        Some(p) => Some((super::read(p)?, p)),
        None => None,
    };
    parse_prism(
        (&tra_text, tra),
        (&lab_text, lab),
        sta_text.as_ref().map(|(t, p)| (t.as_str(), *p)),
    )
}

/// Parse the texts of the `.tra`, `.lab` and (optional) `.sta` files, each with its path.
pub fn parse_prism(
    tra: (&str, &Path),
    lab: (&str, &Path),
    sta: Option<(&str, &Path)>,
) -> Result<ImportedModel, MdpError> {
    let (text, path) = tra;
    let mut lines = super::numbered_lines(text).filter(|(_, l)| !l.trim().is_empty());
    let Some((hl, head)) = lines.next() else {
        return Err(at_line(
            path,
            1,
            "the .tra file is empty; it should start with `states [choices] transitions`",
        ));
    };
    let (n, n_choices, n_trans, is_mdp) = tra_header(head, hl, path)?;
    // (state, choice index) → (action, first line, targets); BTreeMap keeps them in order.
    let mut choices: BTreeMap<(usize, usize), ChoiceLines> = BTreeMap::new();
    let mut n_lines = 0usize;
    let mut last = hl;
    for (l, line) in lines {
        last = l;
        let f: Vec<&str> = line.split_whitespace().collect();
        let (s, c, t, p, a) = match (is_mdp, f.len()) {
            (false, 3) => (f[0], "0", f[1], f[2], None),
            (true, 4) => (f[0], f[1], f[2], f[3], None),
            (true, 5) => (f[0], f[1], f[2], f[3], Some(f[4])),
            _ => {
                return Err(at_line(
                    path,
                    l,
                    format!(
                        "`{}` is not a transition; write `{}`",
                        line.trim(),
                        if is_mdp {
                            "source choice target probability [action]"
                        } else {
                            "source target probability"
                        }
                    ),
                ));
            }
        };
        let s = parse_state(s, n, "source", path, l)?;
        let c = c.parse::<usize>().map_err(|_| {
            at_line(
                path,
                l,
                format!("choice `{c}` is not a choice index; write a non-negative integer"),
            )
        })?;
        let t = parse_state(t, n, "target", path, l)?;
        let p = parse_probability(p, path, l)?;
        let entry = choices.entry((s, c)).or_insert_with(|| (a.map(str::to_string), l, Vec::new()));
        if entry.0.as_deref() != a {
            return Err(at_line(
                path,
                l,
                format!(
                    "choice {c} of state {s} is labelled `{}` here and `{}` at line {}; give \
                     the transitions of one choice one action",
                    a.unwrap_or(""),
                    entry.0.as_deref().unwrap_or(""),
                    entry.1
                ),
            ));
        }
        entry.2.push((t, p, l));
        n_lines += 1;
    }
    if n_lines != n_trans {
        return Err(at_line(
            path,
            if n_lines < n_trans { last } else { hl },
            format!(
                "the first line declares {n_trans} transitions but the file has {n_lines}; {}",
                if n_lines < n_trans { "it is truncated" } else { "fix the count" }
            ),
        ));
    }
    if let Some(nc) = n_choices {
        if nc != choices.len() {
            return Err(at_line(
                path,
                hl,
                format!(
                    "the first line declares {nc} choices but the file has {}; fix the count",
                    choices.len()
                ),
            ));
        }
    }
    let mut m = choices_in_order(choices, n, path, hl)?;
    parse_lab(lab, &mut m)?;
    if let Some(sta) = sta {
        parse_sta(sta, &mut m)?;
    }
    Ok(m)
}

/// The first line of a `.tra` file (`head`, at line `hl`): the number of states, of
/// choices (MDP only) and of transitions, and whether it is an MDP.
fn tra_header(
    head: &str,
    hl: usize,
    path: &Path,
) -> Result<(usize, Option<usize>, usize, bool), MdpError> {
    let counts: Vec<usize> =
        head.split_whitespace().map(|w| w.parse::<usize>()).collect::<Result<_, _>>().map_err(
            |_| {
                at_line(
                    path,
                    hl,
                    format!("`{head}` is not `states [choices] transitions` (whole numbers)"),
                )
            },
        )?;
    if let Some(&n) = counts.first() {
        if n == 0 {
            return Err(at_line(
                path,
                hl,
                format!("`{head}` declares no states; a model needs at least one (its initial)"),
            ));
        }
        crate::limits::check_states(n as u128).map_err(|e| {
            at_line(path, hl, format!("the header declares {e}; use a smaller model"))
        })?;
    }
    match counts[..] {
        [n, m] => Ok((n, None, m, false)),
        [n, c, m] => Ok((n, Some(c), m, true)),
        _ => Err(at_line(
            path,
            hl,
            format!(
                "`{head}` is not `states transitions` (DTMC) or `states choices transitions` (MDP)"
            ),
        )),
    }
}

/// The model of `n` states with the `.tra` file's choices, checking that each state's
/// choices are numbered 0, 1, … in order.
fn choices_in_order(
    choices: BTreeMap<(usize, usize), ChoiceLines>,
    n: usize,
    path: &Path,
    hl: usize,
) -> Result<ImportedModel, MdpError> {
    let mut m = ImportedModel {
        states: (0..n)
            .map(|s| ImportedState {
                name: s.to_string(),
                labels: Vec::new(),
                at: (path.to_path_buf(), hl),
            })
            .collect(),
        choices: Vec::with_capacity(choices.len()),
    };
    let mut prev: Option<(usize, usize)> = None;
    for ((s, c), (label, l, targets)) in choices {
        // Choice indices of a state must be 0, 1, … in order.
        let expected = match prev {
            Some((ps, pc)) if ps == s => pc + 1,
            _ => 0,
        };
        if c != expected {
            return Err(at_line(
                path,
                l,
                format!(
                    "state {s} has choice {c} but no choice {expected}; number the choices of a state 0, 1, …"
                ),
            ));
        }
        prev = Some((s, c));
        m.choices.push(ImportedChoice {
            state: s,
            label,
            index: c,
            targets,
            at: (path.to_path_buf(), l),
        });
    }
    Ok(m)
}

fn parse_lab((text, path): (&str, &Path), m: &mut ImportedModel) -> Result<(), MdpError> {
    let n = m.states.len();
    let mut lines = super::numbered_lines(text).filter(|(_, l)| !l.trim().is_empty());
    let Some((hl, head)) = lines.next() else {
        return Err(at_line(
            path,
            1,
            "the .lab file is empty; it should start with `0=\"init\" 1=\"deadlock\" …`",
        ));
    };
    let mut names: BTreeMap<usize, String> = BTreeMap::new();
    for decl in head.split_whitespace() {
        let parsed = decl.split_once('=').and_then(|(i, name)| {
            let name = name.strip_prefix('"')?.strip_suffix('"')?;
            Some((i.parse::<usize>().ok()?, name.to_string()))
        });
        match parsed {
            Some((i, name)) if !name.is_empty() => {
                if let Some(first) = names.insert(i, name) {
                    return Err(at_line(
                        path,
                        hl,
                        format!(
                            "label index {i} is declared twice (`{i}=\"{first}\"` and \
                             `{decl}`); give each label its own index"
                        ),
                    ));
                }
            }
            _ => {
                return Err(at_line(
                    path,
                    hl,
                    format!("`{decl}` is not a label declaration; write `index=\"name\"`"),
                ));
            }
        }
    }
    // The line each state's labels are on: a state listed twice would have its labels
    // merged (or, read by another tool, overwritten).
    let mut listed: Vec<Option<usize>> = vec![None; n];
    for (l, line) in lines {
        let Some((s, rest)) = line.split_once(':') else {
            return Err(at_line(path, l, format!("`{}` is not `state: label …`", line.trim())));
        };
        let s = parse_state(s, n, "state", path, l)?;
        if let Some(first) = listed[s].replace(l) {
            return Err(at_line(
                path,
                l,
                format!("state {s} is listed twice (first on line {first}); list its labels once"),
            ));
        }
        for w in rest.split_whitespace() {
            let name = w.parse::<usize>().ok().and_then(|i| names.get(&i)).ok_or_else(|| {
                at_line(
                    path,
                    l,
                    format!("label index `{w}` is not declared on line {hl}; declare it there as `{w}=\"name\"`"),
                )
            })?;
            m.states[s].labels.push(name.clone());
        }
        m.states[s].at = (path.to_path_buf(), l);
    }
    Ok(())
}

fn parse_sta((text, path): (&str, &Path), m: &mut ImportedModel) -> Result<(), MdpError> {
    let n = m.states.len();
    let mut lines = super::numbered_lines(text).filter(|(_, l)| !l.trim().is_empty());
    let Some((hl, head)) = lines.next() else {
        return Err(at_line(path, 1, "the .sta file is empty; it should start with `(v1,…,vn)`"));
    };
    let vars: Vec<&str> = head
        .trim()
        .strip_prefix('(')
        .and_then(|h| h.strip_suffix(')'))
        .ok_or_else(|| at_line(path, hl, format!("`{}` is not `(v1,…,vn)`", head.trim())))?
        .split(',')
        .map(str::trim)
        .collect();
    let mut seen = vec![false; n];
    for (l, line) in lines {
        let parsed = line
            .split_once(':')
            .and_then(|(s, v)| Some((s, v.trim().strip_prefix('(')?.strip_suffix(')')?)));
        let Some((s, values)) = parsed else {
            return Err(at_line(path, l, format!("`{}` is not `state:(x1,…,xn)`", line.trim())));
        };
        let s = parse_state(s, n, "state", path, l)?;
        let values: Vec<&str> = values.split(',').map(str::trim).collect();
        if values.len() != vars.len() {
            return Err(at_line(
                path,
                l,
                format!(
                    "{} values for the {} variables of line {hl}; give one value per variable",
                    values.len(),
                    vars.len()
                ),
            ));
        }
        m.states[s].name =
            vars.iter().zip(&values).map(|(v, x)| format!("{v}={x}")).collect::<Vec<_>>().join(",");
        seen[s] = true;
    }
    if let Some(s) = seen.iter().position(|&x| !x) {
        return Err(at_line(
            path,
            hl,
            format!("state {s} has no valuation; the file is truncated or misses a line"),
        ));
    }
    Ok(())
}
