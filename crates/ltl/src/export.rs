//! Export of a [`Dfa`]: merged edges with simplified guards, HOA v1, DOT and JSON.
//!
//! Guards are read from the automaton's own representation, one state at a time: over
//! the full alphabet from the state's decision diagram (ISOP on BDDs, [`crate::guard`]),
//! so the cost follows the diagram and the edges, never the 2^|AP| letters (factored
//! guards convert a diagram to another variable order only where it is no larger there
//! and the conversion takes at most about twice its nodes per AP); over a restricted
//! alphabet from its dense row. Every format is written as it is made
//! ([`Dfa::write_to`], through any `io::Write`), and [`Dfa::export_size`] measures an
//! export (edges and guard literals) before a byte of it is written, for a budget
//! ([`Dfa::check_export`], [`LtlError::OutputTooLarge`]).
//!
//! With the full alphabet, the guards out of one state are disjoint and cover every
//! valuation of the APs. With a restricted alphabet, valuations outside it are
//! don't-cares for [`Dfa::edges`], DOT and JSON (guards are disjoint and complete on the
//! given letters, and may overlap elsewhere); HOA output uses exact guards instead (each
//! edge holds exactly its letters), so it stays deterministic, and it does not claim
//! `complete`.
//!
//! Guards are irredundant sums of products by default; [`GuardForm::Factored`] writes
//! the same functions as nested `&` and `|` ([`crate::guard`]), which is far shorter
//! where sums of products are exponential (`docs/results/bench-guards.md`).
//!
//! A DFA of finite traces ([`Semantics::Finite`]) says so in each format: JSON has
//! `"semantics": "ltlf"` (co-safe automata have no such field, so their bytes are as
//! before), HOA a header `ltl-irl-semantics: ltlf` and a comment (its `{0}` marks are
//! the final states of a finite-word automaton, not Büchi acceptance; HOA has no
//! acceptance condition for finite words), DOT a comment.

use crate::dfa::{Dfa, DfaState, Semantics, Table};
use crate::diagram::Marks;
use crate::error::LtlError;
use crate::guard::{Cube, Guards, MAX_ISOP_VARS, Row, cover, rendered_aps, show, show_hoa};
use serde::ser::{Serialize, SerializeMap, SerializeSeq, Serializer};
use std::collections::HashMap;
use std::io::{self, Write};
use std::ops::Range;

/// An output format of [`Dfa::write_to`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum ExportFormat {
    /// HOA v1 ([`Dfa::to_hoa`]).
    Hoa,
    /// Graphviz DOT ([`Dfa::to_dot`]).
    Dot,
    /// JSON ([`Dfa::to_json`]), pretty-printed, with a final newline.
    Json,
}

impl ExportFormat {
    /// Whether guards are exact (HOA) rather than using the letters outside a restricted
    /// alphabet as don't-cares (DOT, JSON).
    fn exact(self) -> bool {
        self == ExportFormat::Hoa
    }
}

/// How an export writes its guards.
///
/// A sum of products is what a reader expects, and for most automata it is also the
/// shortest form; but some functions have only exponentially long ones: the edge that
/// sees pairs J of (F p1 | F q1) & … & (F pn | F qn) needs 2^|J| cubes, so the export of
/// n pairs has about 4^n literals. A factored guard is read off the decision diagram
/// instead and has 2n literals there.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash)]
pub enum GuardForm {
    /// Irredundant sums of products (Minato–Morreale ISOP): `(a & !b) | c`.
    #[default]
    Sop,
    /// Nested `&` and `|` over literals, from each guard's BDD by its dominators (a node
    /// on every path to `true` or to `false` splits the guard into a conjunction or a
    /// disjunction) and Shannon expansion where there is none: `(a | b) & (c | d)`.
    /// The BDDs order the APs by their first appearance in the formula (a state's
    /// decision diagram, ordered by AP name, is converted first where that differs and
    /// is no larger), so that `(F p0 | F q0) & (F p1 | F q1)` keeps each pair together;
    /// an automaton handed its table ([`Dfa::from_parts`]) uses the AP order. Over a
    /// restricted alphabet (whose other letters are don't-cares for DOT and JSON) the
    /// guards are the covers, written as expressions. A guard that is a single cube is
    /// written as the cube, so many automata export the same bytes either way; JSON
    /// says `"guards": "factored"`.
    Factored,
}

impl GuardForm {
    /// The form's name on the command line and in JSON: `sop`, `factored`.
    pub fn name(self) -> &'static str {
        match self {
            GuardForm::Sop => "sop",
            GuardForm::Factored => "factored",
        }
    }

    /// The form named `name` ([`GuardForm::name`]).
    pub fn from_name(name: &str) -> Option<GuardForm> {
        [GuardForm::Sop, GuardForm::Factored].into_iter().find(|g| g.name() == name)
    }
}

/// The size of an export ([`Dfa::export_size`]): its merged edges and the literals of
/// their guards (`true` and `false` have none).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct ExportSize {
    /// Merged edges, one per (source, target) pair.
    pub edges: u64,
    /// Literals of all guards.
    pub literals: u64,
}

impl ExportSize {
    /// What the budget of [`Dfa::check_export`] counts: an edge and each of its literals
    /// are one entry each.
    pub fn entries(self) -> u64 {
        self.edges.saturating_add(self.literals)
    }
}

/// The default budget of [`Dfa::check_export`]: 2^26 entries (edges plus guard
/// literals), about 0.5 GB of HOA or JSON at most (a literal is at most a few bytes, an
/// edge a line of JSON).
pub const DEFAULT_MAX_OUTPUT: u64 = 1 << 26;

/// Per-export scratch: the diagram walk's marks, the Boolean arena of the guards and
/// the row they are written to.
#[derive(Default)]
struct Scratch {
    marks: Marks,
    leaves: Vec<u32>,
    guards: Guards,
    row: Row,
}

/// Most guard literals an [`Export`] keeps from its measurement for the writing (about
/// 16 MB), so that guards made by the general ISOP are made once; a larger export makes
/// them again as it writes, in the memory of one state.
const KEEP_MAX_LITERALS: usize = 1 << 20;

/// All states' rows one after another, and the end of each state's edges in them.
type Kept = (Row, Vec<usize>);

/// An export measured against its budget and ready to be written
/// ([`Dfa::prepare_export`]); where it is small it holds the rows it measured, which
/// [`Export::write_to`] then writes without making them again.
pub struct Export<'a> {
    dfa: &'a Dfa,
    format: ExportFormat,
    form: GuardForm,
    size: ExportSize,
    /// All states' rows one after another, and the end of each state's edges.
    kept: Option<Kept>,
}

impl Export<'_> {
    /// The size measured.
    pub fn size(&self) -> ExportSize {
        self.size
    }

    /// Writes the export, the bytes of [`Dfa::write_to`].
    pub fn write_to(&self, out: &mut dyn Write) -> io::Result<()> {
        let mut rows = match &self.kept {
            Some((row, ends)) => Rows::Kept { row, ends },
            None => Rows::Made(Box::default(), self.form),
        };
        self.dfa.write_with(self.format, self.form, out, &mut rows)
    }
}

/// Where a writer reads a state's row from: made as it is needed, or kept by
/// [`Dfa::prepare_export`].
enum Rows<'c> {
    Made(Box<Scratch>, GuardForm),
    Kept { row: &'c Row, ends: &'c [usize] },
}

impl Rows<'_> {
    /// The row holding `q`'s edges, and their range in it.
    fn edges(&mut self, dfa: &Dfa, q: usize, exact: bool) -> (&Row, Range<usize>) {
        match self {
            Rows::Made(scratch, form) => {
                dfa.row(q, exact, *form, scratch);
                (&scratch.row, 0..scratch.row.n_edges())
            }
            Rows::Kept { row, ends } => (row, if q == 0 { 0 } else { ends[q - 1] }..ends[q]),
        }
    }
}

impl Dfa {
    fn letter_bits(&self, l: usize) -> u64 {
        match &self.letters {
            None => l as u64,
            Some(ls) => ls[l].0,
        }
    }

    /// [`Dfa::row_covers`] without a budget: the whole row, to be written.
    fn row(&self, q: usize, exact: bool, form: GuardForm, scratch: &mut Scratch) {
        self.row_covers(q, exact, form, scratch, u64::MAX);
    }

    /// Targets of `q` in order of first letter, with their guards in `form`, in
    /// `scratch.row`; `exact` disables don't-cares outside a restricted alphabet. Where
    /// the row's entries (edges plus literals) pass `max_entries`, it may stop there,
    /// short of its last edges, of all its covers or of the rest of a factored guard: a
    /// measurement against a budget needs no more (one state of a large automaton can
    /// have millions of guard literals). Whether the row is whole.
    fn row_covers(
        &self,
        q: usize,
        exact: bool,
        form: GuardForm,
        scratch: &mut Scratch,
        max_entries: u64,
    ) -> bool {
        let factored = form == GuardForm::Factored;
        scratch.row.reset(factored);
        match &self.table {
            Table::Diagrams { nodes, roots } => {
                nodes.leaves(roots[q], &mut scratch.marks, q as u32, &mut scratch.leaves);
                let row = &mut scratch.row;
                // A permutation of the APs, or the AP order.
                let order: &[u32] = match self.guard_order.0.len() == self.aps.len() {
                    true => &self.guard_order.0,
                    false => &[],
                };
                scratch.guards.covers(nodes, roots[q], &scratch.leaves, order, row, max_entries)
            }
            Table::Dense(delta) if factored && self.letters.is_none() => {
                let (row, targets) = self.dense_row(delta, q);
                scratch.guards.factor_table(self.aps.len(), row, &targets, &mut scratch.row);
                true
            }
            Table::Dense(delta) => {
                for (t, cubes) in self.dense_row_covers(delta, q, exact) {
                    scratch.row.push(t, &cubes);
                }
                true
            }
        }
    }

    /// The row of `q` in the dense table `delta`, and its targets in order of first
    /// letter.
    fn dense_row<'d>(&self, delta: &'d [u32], q: usize) -> (&'d [u32], Vec<u32>) {
        let m = self.n_letters();
        let row = &delta[q * m..(q + 1) * m];
        let mut targets: Vec<u32> = Vec::new();
        for &s in row {
            if !targets.contains(&s) {
                targets.push(s);
            }
        }
        (row, targets)
    }

    /// [`Dfa::row_covers`] of a dense row, by ISOP on its truth table over the APs it
    /// reads.
    fn dense_row_covers(&self, delta: &[u32], q: usize, exact: bool) -> Vec<(u32, Vec<Cube>)> {
        let m = self.n_letters();
        let (row, targets) = self.dense_row(delta, q);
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
        self.edges_as(GuardForm::Sop)
    }

    /// [`Dfa::edges`] with guards in `form`.
    pub fn edges_as(&self, form: GuardForm) -> Vec<(DfaState, DfaState, String)> {
        let mut out = Vec::new();
        let mut scratch = Scratch::default();
        let aps = rendered_aps(&self.aps);
        for q in 0..self.n_states() {
            self.row(q, false, form, &mut scratch);
            for (t, guard) in scratch.row.iter() {
                let mut g = String::new();
                show(&mut g, &guard, &aps);
                out.push((DfaState(q as u32), DfaState(t), g));
            }
        }
        out
    }

    /// The size of the export in `format`: its edges and guard literals, from the same
    /// guards [`Dfa::write_to`] writes (computed state by state and dropped, so the
    /// memory is one state's).
    pub fn export_size(&self, format: ExportFormat) -> ExportSize {
        self.export_size_as(format, GuardForm::Sop)
    }

    /// [`Dfa::export_size`] with guards in `form`.
    pub fn export_size_as(&self, format: ExportFormat, form: GuardForm) -> ExportSize {
        self.measure(format, form, None, u64::MAX).0
    }

    /// The export's size, with all states' rows one after another and the end of each
    /// state's edges while they have at most `keep` literals (none kept for `None`); the
    /// states measured, all of them unless the size passed `max_entries` before the
    /// last; and whether the size is all of those states' (the measurement stops where
    /// it passes `max_entries`, possibly within a state's row: the guards of an export far
    /// over its budget cost as much to make as to write).
    fn measure(
        &self,
        format: ExportFormat,
        form: GuardForm,
        keep: Option<usize>,
        max_entries: u64,
    ) -> (ExportSize, Option<Kept>, usize, bool) {
        let mut size = ExportSize::default();
        let mut scratch = Scratch::default();
        let mut kept = keep.map(|_| {
            let mut row = Row::default();
            row.reset(form == GuardForm::Factored);
            (row, Vec::with_capacity(self.n_states()))
        });
        for q in 0..self.n_states() {
            let left = max_entries - size.entries();
            let whole = self.row_covers(q, format.exact(), form, &mut scratch, left);
            size.edges += scratch.row.n_edges() as u64;
            size.literals += scratch.row.n_literals() as u64;
            if size.entries() > max_entries {
                return (size, None, q + 1, whole && q + 1 == self.n_states());
            }
            if let (Some((row, ends)), Some(keep)) = (&mut kept, keep) {
                if row.n_literals() + scratch.row.n_literals() > keep {
                    kept = None;
                } else {
                    row.append(&scratch.row);
                    ends.push(row.n_edges());
                }
            }
        }
        (size, kept, self.n_states(), true)
    }

    /// [`Dfa::export_size`], refused with [`LtlError::OutputTooLarge`] (naming the size
    /// and the budget) when its [`ExportSize::entries`] are more than `max_entries`:
    /// the check before an export is written.
    pub fn check_export(
        &self,
        format: ExportFormat,
        max_entries: u64,
    ) -> Result<ExportSize, LtlError> {
        self.prepare_export(format, max_entries).map(|e| e.size())
    }

    /// [`Dfa::check_export`] with guards in `form`.
    pub fn check_export_as(
        &self,
        format: ExportFormat,
        form: GuardForm,
        max_entries: u64,
    ) -> Result<ExportSize, LtlError> {
        self.prepare_export_as(format, form, max_entries).map(|e| e.size())
    }

    /// [`Dfa::check_export`], and the export ready to write: the rows it measured are
    /// kept where they have at most about a million guard literals, so that
    /// [`Export::write_to`] does not make them again.
    pub fn prepare_export(
        &self,
        format: ExportFormat,
        max_entries: u64,
    ) -> Result<Export<'_>, LtlError> {
        self.prepare_export_as(format, GuardForm::Sop, max_entries)
    }

    /// [`Dfa::prepare_export`] with guards in `form`.
    pub fn prepare_export_as(
        &self,
        format: ExportFormat,
        form: GuardForm,
        max_entries: u64,
    ) -> Result<Export<'_>, LtlError> {
        self.prepare_export_keeping(format, form, max_entries, KEEP_MAX_LITERALS)
    }

    /// [`Dfa::prepare_export_as`], keeping the rows while they have at most `keep`
    /// literals.
    fn prepare_export_keeping(
        &self,
        format: ExportFormat,
        form: GuardForm,
        max_entries: u64,
        keep: usize,
    ) -> Result<Export<'_>, LtlError> {
        let (size, kept, measured, whole) = self.measure(format, form, Some(keep), max_entries);
        if size.entries() > max_entries {
            return Err(LtlError::OutputTooLarge {
                edges: size.edges,
                literals: size.literals,
                limit: max_entries,
                measured,
                states: self.n_states(),
                whole,
                form,
            });
        }
        Ok(Export { dfa: self, format, form, size, kept })
    }

    /// Writes the automaton in `format` to `out` as it is made, a state at a time (no
    /// whole document in memory): the bytes of [`Dfa::to_hoa`], [`Dfa::to_dot`], and of
    /// [`Dfa::to_json`] pretty-printed with a final newline. Wrap a file in a
    /// `BufWriter`.
    pub fn write_to(&self, format: ExportFormat, out: &mut dyn Write) -> io::Result<()> {
        self.write_to_as(format, GuardForm::Sop, out)
    }

    /// [`Dfa::write_to`] with guards in `form`.
    pub fn write_to_as(
        &self,
        format: ExportFormat,
        form: GuardForm,
        out: &mut dyn Write,
    ) -> io::Result<()> {
        self.write_with(format, form, out, &mut Rows::Made(Box::default(), form))
    }

    fn write_with(
        &self,
        format: ExportFormat,
        form: GuardForm,
        out: &mut dyn Write,
        rows: &mut Rows,
    ) -> io::Result<()> {
        match format {
            ExportFormat::Hoa => self.write_hoa(out, rows),
            ExportFormat::Dot => self.write_dot(out, rows),
            ExportFormat::Json => self.write_json(out, form, rows),
        }
    }

    /// The automaton as JSON:
    /// `{"aps": [...], "states": n, "initial": 0, "accepting": [...], "rejecting": [...],
    /// "edges": [{"from": q, "to": q', "guard": "a & !b"}, ...]}`; `rejecting` lists the
    /// trap (empty when there is none). A DFA of [`Semantics::Finite`] also has
    /// `"semantics": "ltlf"` (a trace is accepted when it ends in an accepting state);
    /// without the field the automaton is co-safe (accepting states absorbing). Factored
    /// guards ([`Dfa::write_to_as`] with [`GuardForm::Factored`]) add `"guards":
    /// "factored"`; without the field guards are sums of products. Keys are
    /// written in alphabetical order; for a large automaton, [`Dfa::write_to`] streams
    /// the same text instead of building the value.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(JsonView(self)).unwrap_or(serde_json::Value::Null)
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
    /// states and no `terminal` property. [`Dfa::write_to`] streams the same text.
    pub fn to_hoa(&self) -> String {
        self.to_text(ExportFormat::Hoa)
    }

    /// The automaton in Graphviz DOT: circles labelled with the state number and its
    /// obligation, accepting states double circles, the trap grey, edges labelled with
    /// their guards. [`Dfa::write_to`] streams the same text.
    pub fn to_dot(&self) -> String {
        self.to_text(ExportFormat::Dot)
    }

    fn to_text(&self, format: ExportFormat) -> String {
        let mut bytes = Vec::new();
        // Writing to a vector fails only when out of memory; the text is UTF-8.
        let _ = self.write_to(format, &mut bytes);
        String::from_utf8(bytes).unwrap_or_default()
    }

    fn write_hoa(&self, s: &mut dyn Write, rows: &mut Rows) -> io::Result<()> {
        writeln!(s, "HOA: v1")?;
        writeln!(s, "States: {}", self.n_states())?;
        writeln!(s, "Start: {}", self.initial)?;
        write!(s, "AP: {}", self.aps.len())?;
        for a in &self.aps {
            write!(s, " \"{}\"", escape(a))?;
        }
        writeln!(s)?;
        writeln!(s, "acc-name: Buchi")?;
        writeln!(s, "Acceptance: 1 Inf(0)")?;
        let complete = if self.letters.is_none() { " complete" } else { "" };
        let finite = self.semantics == Semantics::Finite;
        let terminal = if finite { "" } else { " terminal" };
        writeln!(
            s,
            "properties: trans-labels explicit-labels state-acc deterministic{complete}{terminal}"
        )?;
        if finite {
            writeln!(s, "ltl-irl-semantics: ltlf")?;
            writeln!(
                s,
                "/* finite words (LTLf): a non-empty word is accepted when its run ends in a \
                 state marked {{0}}; the marks are final states, not Buchi acceptance */"
            )?;
        }
        if let Some(ls) = &self.letters {
            writeln!(
                s,
                "/* restricted to {} letters; other valuations have no transition */",
                ls.len()
            )?;
        }
        writeln!(s, "--BODY--")?;
        let mut text = String::new();
        for q in 0..self.n_states() {
            let acc = if self.accepting[q] { " {0}" } else { "" };
            text.push_str("State: ");
            push_int(&mut text, q as u64);
            text.push_str(" \"");
            escape_into(&mut text, &self.state_names[q]);
            text.push('"');
            text.push_str(acc);
            text.push('\n');
            let (row, edges) = rows.edges(self, q, true);
            for (t, guard) in row.iter_edges(edges) {
                text.push('[');
                show_hoa(&mut text, &guard);
                text.push_str("] ");
                push_int(&mut text, u64::from(t));
                text.push('\n');
            }
            flush_if_large(s, &mut text)?;
        }
        text.push_str("--END--\n");
        s.write_all(text.as_bytes())
    }

    fn write_dot(&self, s: &mut dyn Write, rows: &mut Rows) -> io::Result<()> {
        writeln!(s, "digraph dfa {{")?;
        if self.semantics == Semantics::Finite {
            writeln!(
                s,
                "  // finite traces (LTLf): a trace is accepted when it ends in a double circle"
            )?;
        }
        writeln!(s, "  rankdir=LR;")?;
        writeln!(s, "  node [shape=circle];")?;
        writeln!(s, "  init [shape=point, label=\"\"];")?;
        writeln!(s, "  init -> {};", self.initial)?;
        for q in 0..self.n_states() {
            let extra = if self.accepting[q] {
                ", shape=doublecircle"
            } else if self.trap == Some(q as u32) {
                ", style=filled, fillcolor=lightgrey"
            } else {
                ""
            };
            writeln!(s, "  {q} [label=\"{q}\\n{}\"{extra}];", escape(&self.state_names[q]))?;
        }
        let aps = rendered_aps(&self.aps);
        let (mut text, mut g) = (String::new(), String::new());
        for q in 0..self.n_states() {
            let (row, edges) = rows.edges(self, q, false);
            for (t, guard) in row.iter_edges(edges) {
                g.clear();
                show(&mut g, &guard, &aps);
                text.push_str("  ");
                push_int(&mut text, q as u64);
                text.push_str(" -> ");
                push_int(&mut text, u64::from(t));
                text.push_str(" [label=\"");
                escape_into(&mut text, &g);
                text.push_str("\"];\n");
            }
            flush_if_large(s, &mut text)?;
        }
        text.push_str("}\n");
        s.write_all(text.as_bytes())
    }

    /// The bytes of [`Dfa::to_json`] pretty-printed by `serde_json` (two-space indent)
    /// with a final newline, written by hand a state at a time: serde's pretty
    /// printer spent most of a large export formatting and escaping. A test compares
    /// both on every automaton of the export tests.
    fn write_json(&self, s: &mut dyn Write, form: GuardForm, rows: &mut Rows) -> io::Result<()> {
        let mut text = String::from("{\n");
        let accepting = (0..self.n_states()).filter(|&q| self.accepting[q]).map(|q| q as u64);
        json_ints(&mut text, "accepting", accepting);
        text.push_str("  \"aps\": ");
        if self.aps.is_empty() {
            text.push_str("[]");
        } else {
            text.push('[');
            for (k, a) in self.aps.iter().enumerate() {
                text.push_str(if k == 0 { "\n    " } else { ",\n    " });
                json_str(&mut text, a);
            }
            text.push_str("\n  ]");
        }
        text.push_str(",\n  \"edges\": [");
        let aps = rendered_aps(&self.aps);
        let mut g = String::new();
        let mut first = true;
        for q in 0..self.n_states() {
            let (row, edges) = rows.edges(self, q, false);
            for (t, guard) in row.iter_edges(edges) {
                g.clear();
                show(&mut g, &guard, &aps);
                text.push_str(if first {
                    "\n    {\n      \"from\": "
                } else {
                    ",\n    {\n      \"from\": "
                });
                first = false;
                push_int(&mut text, q as u64);
                text.push_str(",\n      \"guard\": ");
                json_str(&mut text, &g);
                text.push_str(",\n      \"to\": ");
                push_int(&mut text, u64::from(t));
                text.push_str("\n    }");
            }
            flush_if_large(s, &mut text)?;
        }
        text.push_str(if first { "],\n" } else { "\n  ],\n" });
        if form == GuardForm::Factored {
            text.push_str("  \"guards\": ");
            json_str(&mut text, form.name());
            text.push_str(",\n");
        }
        text.push_str("  \"initial\": ");
        push_int(&mut text, u64::from(self.initial));
        text.push_str(",\n");
        json_ints(&mut text, "rejecting", self.trap.iter().map(|&t| u64::from(t)));
        if self.semantics == Semantics::Finite {
            text.push_str("  \"semantics\": ");
            json_str(&mut text, self.semantics.name());
            text.push_str(",\n");
        }
        text.push_str("  \"states\": ");
        push_int(&mut text, self.n_states() as u64);
        text.push_str("\n}\n");
        s.write_all(text.as_bytes())
    }
}

/// The JSON form of a [`Dfa`], serialised as it is read: keys in alphabetical order
/// (the order of a `serde_json::Value`'s map), the edges made a state at a time.
struct JsonView<'a>(&'a Dfa);

/// The edges of a [`JsonView`].
struct JsonEdges<'a>(&'a Dfa);

/// One edge of [`JsonEdges`].
struct JsonEdge<'a> {
    from: usize,
    to: u32,
    guard: &'a str,
}

impl Serialize for JsonView<'_> {
    fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        let dfa = self.0;
        let accepting: Vec<usize> = (0..dfa.n_states()).filter(|&q| dfa.accepting[q]).collect();
        let rejecting: Vec<u32> = dfa.trap.into_iter().collect();
        let mut m = ser.serialize_map(None)?;
        m.serialize_entry("accepting", &accepting)?;
        m.serialize_entry("aps", &dfa.aps)?;
        m.serialize_entry("edges", &JsonEdges(dfa))?;
        m.serialize_entry("initial", &dfa.initial)?;
        m.serialize_entry("rejecting", &rejecting)?;
        if dfa.semantics == Semantics::Finite {
            m.serialize_entry("semantics", dfa.semantics.name())?;
        }
        m.serialize_entry("states", &dfa.n_states())?;
        m.end()
    }
}

impl Serialize for JsonEdges<'_> {
    fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        let dfa = self.0;
        let mut scratch = Scratch::default();
        let aps = rendered_aps(&dfa.aps);
        let mut guard = String::new();
        let mut seq = ser.serialize_seq(None)?;
        for q in 0..dfa.n_states() {
            dfa.row(q, false, GuardForm::Sop, &mut scratch);
            for (t, g) in scratch.row.iter() {
                guard.clear();
                show(&mut guard, &g, &aps);
                seq.serialize_element(&JsonEdge { from: q, to: t, guard: &guard })?;
            }
        }
        seq.end()
    }
}

impl Serialize for JsonEdge<'_> {
    fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        let mut m = ser.serialize_map(Some(3))?;
        m.serialize_entry("from", &self.from)?;
        m.serialize_entry("guard", self.guard)?;
        m.serialize_entry("to", &self.to)?;
        m.end()
    }
}

/// Escapes `\` and `"` for a double-quoted HOA or DOT string.
fn escape(x: &str) -> String {
    let mut out = String::with_capacity(x.len());
    escape_into(&mut out, x);
    out
}

/// Appends `x` to `out` with `\` and `"` escaped, as [`escape`].
fn escape_into(out: &mut String, x: &str) {
    for c in x.chars() {
        if c == '\\' || c == '"' {
            out.push('\\');
        }
        out.push(c);
    }
}

/// Appends the decimal digits of `x`.
fn push_int(out: &mut String, x: u64) {
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    let mut x = x;
    loop {
        i -= 1;
        buf[i] = b'0' + (x % 10) as u8;
        x /= 10;
        if x == 0 {
            break;
        }
    }
    // The digits are ASCII, so always UTF-8.
    out.push_str(std::str::from_utf8(&buf[i..]).unwrap_or_default());
}

/// Appends `x` as a JSON string, escaped as `serde_json` escapes it (quotes,
/// backslashes and control characters; other text as it is).
fn json_str(out: &mut String, x: &str) {
    if x.bytes().all(|b| b >= 0x20 && b != b'"' && b != b'\\') {
        out.push('"');
        out.push_str(x);
        out.push('"');
    } else {
        // serde_json's own escaping for the rare string that needs it.
        out.push_str(&serde_json::to_string(x).unwrap_or_default());
    }
}

/// Appends a pretty-printed `"key": [ints],` line group at the top level of the JSON
/// export (`[]` when empty, as serde_json prints it).
fn json_ints(out: &mut String, key: &str, xs: impl Iterator<Item = u64>) {
    out.push_str("  \"");
    out.push_str(key);
    out.push_str("\": [");
    let mut any = false;
    for x in xs {
        out.push_str(if any { ",\n    " } else { "\n    " });
        any = true;
        push_int(out, x);
    }
    out.push_str(if any { "\n  ],\n" } else { "],\n" });
}

/// Writes `text` to `s` and clears it once it holds more than 64 KiB, so that an export
/// streams in large writes and its memory stays bounded.
fn flush_if_large(s: &mut dyn Write, text: &mut String) -> io::Result<()> {
    if text.len() > 1 << 16 {
        s.write_all(text.as_bytes())?;
        text.clear();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BuildOptions, Semantics};

    /// An export written from kept rows, from rows kept for part of the states and then
    /// dropped, and from rows made as it writes, has the bytes of [`Dfa::write_to`].
    #[test]
    fn kept_and_remade_rows_write_the_same_bytes() {
        let cases = [
            ("F a & F b & F c & F d", Semantics::CoSafe),
            ("(a U b) | (c U (d & X e))", Semantics::CoSafe),
            ("G(p1 -> F q1) & G(p2 -> F q2) & G(p3 -> F q3)", Semantics::Finite),
            // A quoted name: JSON escapes the quotes of its guards.
            ("F \"a b\" & (c U \"d\\\\e\")", Semantics::CoSafe),
        ];
        for (f, semantics) in cases {
            let dfa = Dfa::build_as(f, semantics, &BuildOptions::default()).unwrap();
            let formats = [ExportFormat::Hoa, ExportFormat::Dot, ExportFormat::Json];
            for (format, form) in
                formats.into_iter().flat_map(|f| [(f, GuardForm::Sop), (f, GuardForm::Factored)])
            {
                let mut direct = Vec::new();
                dfa.write_to_as(format, form, &mut direct).unwrap();
                if format == ExportFormat::Json && form == GuardForm::Sop {
                    let serde = serde_json::to_string_pretty(&dfa.to_json()).unwrap() + "\n";
                    assert_eq!(String::from_utf8(direct.clone()).unwrap(), serde, "{f}");
                }
                let all = dfa.export_size_as(format, form).literals as usize;
                for keep in [0, all / 2, all, usize::MAX] {
                    let export = dfa.prepare_export_keeping(format, form, u64::MAX, keep).unwrap();
                    let what = format!("{f} {format:?} {form:?} keep {keep}");
                    assert_eq!(export.kept.is_some(), keep >= all, "{what}");
                    assert_eq!(export.size(), dfa.export_size_as(format, form));
                    let mut out = Vec::new();
                    export.write_to(&mut out).unwrap();
                    assert_eq!(out, direct, "{what}");
                }
            }
        }
    }
}
