//! The typed errors of the `ltl` crate: parse errors with byte spans, co-safety violations,
//! size limits and malformed hand-built automata, and their caret rendering.

use std::ops::Range;

/// Whose fault an error is: the input's (a formula, a model, a setting to fix) or the
/// run's (a solve that did not converge, a budget reached). Every library error of the
/// workspace answers it (`LtlError::kind`, `mdp::MdpError::kind`, `irl::IrlError::kind`),
/// and both front ends read it: the command line's exit code (2 for bad input, 1 for a
/// failed run) and the Python package's exception class (`FormulaError` and `TaskError`,
/// both `ValueError`, or `SolverError`, a `RuntimeError`).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// A formula that does not parse, is not co-safe, or names propositions the model does
    /// not carry: bad input.
    BadFormula,
    /// Any other bad input: a model, a task file, demonstrations, a setting, θ, a policy.
    BadInput,
    /// A failed run: a solve that did not converge or met a singular system, an answer
    /// that failed its checks, a construction or an iteration over its budget.
    FailedRun,
}

impl ErrorKind {
    /// True for [`ErrorKind::FailedRun`]: the input was fine, the run was not.
    pub fn is_failed_run(self) -> bool {
        self == ErrorKind::FailedRun
    }
}

/// Everything that can go wrong when parsing a formula or building its DFA.
///
/// Spans are byte ranges into the formula text; an empty span (`start == end`) points
/// between two characters (for example at the end of the input).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum LtlError {
    /// A character that starts no token.
    #[error("unknown token '{text}' at {}: expected a proposition, a constant, an operator or a parenthesis", span.start)]
    UnknownToken {
        /// The offending text.
        text: String,
        /// Where it is.
        span: Range<usize>,
    },
    /// A double-quoted proposition without its closing quote.
    #[error("unterminated quoted proposition at {}: add the closing '\"'", span.start)]
    UnterminatedString {
        /// From the opening quote to the end of the input.
        span: Range<usize>,
    },
    /// An operator without the operand that must follow it.
    #[error("expected a formula after '{op}' at {}", span.start)]
    MissingOperand {
        /// The operator, as written.
        op: String,
        /// Where the operand was expected.
        span: Range<usize>,
    },
    /// A token where a formula must start (for example a leading `&` or an empty input).
    #[error("expected a formula at {}, found {found}", span.start)]
    ExpectedFormula {
        /// What was found instead (`end of input` or the token in quotes).
        found: String,
        /// Where.
        span: Range<usize>,
    },
    /// An opening parenthesis that is never closed.
    #[error("unbalanced parenthesis: '(' at {} is never closed; add a ')'", span.start)]
    UnclosedParen {
        /// The opening parenthesis.
        span: Range<usize>,
    },
    /// A closing parenthesis without a matching opening one.
    #[error("unbalanced parenthesis: ')' at {} has no matching '('; remove it or add a '('", span.start)]
    UnmatchedParen {
        /// The closing parenthesis.
        span: Range<usize>,
    },
    /// A token after a complete formula, such as a stray `)` or two adjacent propositions.
    #[error("unexpected {found} at {}: expected an operator or the end of the formula", span.start)]
    UnexpectedToken {
        /// The token in quotes.
        found: String,
        /// Where.
        span: Range<usize>,
    },
    /// Nesting deeper than the parser's limit (protects the stack).
    #[error("formula nested deeper than {limit} levels at {}: simplify or split the formula", span.start)]
    TooDeep {
        /// The nesting limit.
        limit: usize,
        /// Where the limit was exceeded.
        span: Range<usize>,
    },
    /// A numeric constant other than `0` and `1`.
    #[error("unknown constant '{text}' at {}: only 0 (false) and 1 (true) are constants", span.start)]
    BadConstant {
        /// The digits.
        text: String,
        /// Where.
        span: Range<usize>,
    },
    /// After simplification and negation normal form, the formula still uses an operator
    /// outside the co-safe fragment.
    #[error("'{op}' {}is not co-safe: `{formula}` {why}; co-safe formulas use F, U, X (and M) over literals, & and |", at_opt(.span))]
    NotCoSafe {
        /// The offending operator in negation normal form (`G`, `R` or `W`).
        op: String,
        /// The offending subformula, in negation normal form.
        formula: String,
        /// Why no finite prefix can witness it.
        why: String,
        /// Where the subformula was written, when the formula came from text.
        span: Option<Range<usize>>,
    },
    /// More states than [`crate::BuildOptions::max_states`] allows.
    #[error(
        "the DFA has more than {limit} states, the budget max_states = {limit}: raise it (`--max-states`) or simplify the formula"
    )]
    TooManyStates {
        /// The limit that was hit.
        limit: usize,
    },
    /// One state's successor formulas in the symbolic construction need more memory than
    /// [`crate::BuildOptions::max_states`] allows them ([`crate::STORE_BYTES_PER_STATE`]
    /// bytes per state of the budget): a state with far more successors than the budget
    /// of states (`F p1 & … & F p20` has 2^20 from its initial state), found while its
    /// successors are computed, before they become states.
    #[error(
        "the successors of DFA state {state} need more than {} of formulas ({} KiB for each of the budget's max_states = {limit} states): raise it (`--max-states`) or simplify the formula",
        bytes_text(*.limit as u128 * crate::STORE_BYTES_PER_STATE as u128),
        crate::STORE_BYTES_PER_STATE / 1024
    )]
    TooManySuccessors {
        /// The state whose successors were being computed.
        state: usize,
        /// The budget of states.
        limit: usize,
    },
    /// The progression took more steps of work than [`crate::BuildOptions::max_states`]
    /// allows it ([`crate::STEPS_PER_STATE`] per state of the budget): formulas whose
    /// states are large DNFs (`F(X a) & F(X X a) & … & F(X¹⁹ a)`, whose states have up to
    /// 2^19 cubes although its minimal DFA has 21 states), stopped while the DNFs are
    /// being made.
    #[error(
        "the formulas of the DFA's states need more than {steps} steps of work (at state {state}; {} steps for each of the budget's max_states = {limit} states): raise it (`--max-states`) or simplify the formula",
        crate::STEPS_PER_STATE
    )]
    TooMuchWork {
        /// The state whose successors were being computed (0 also for the initial
        /// state's own formula).
        state: usize,
        /// The steps allowed.
        steps: u64,
        /// The budget of states.
        limit: usize,
    },
    /// More table entries (or diagram nodes) than
    /// [`crate::BuildOptions::max_table_entries`] allows; nothing of that size was
    /// allocated.
    #[error("{what} needs {needed} entries of 4 bytes ({}), more than the budget max_table_entries = {limit}: raise it (`--max-table-entries`), restrict the alphabet or simplify the formula", bytes_text(needed.saturating_mul(4)))]
    TooManyEntries {
        /// What needs the entries.
        what: String,
        /// How many it needs.
        needed: u128,
        /// The budget.
        limit: usize,
    },
    /// An export ([`crate::Dfa::write_to`]) with more edges and guard literals than the
    /// budget of [`crate::Dfa::check_export`] allows; nothing was written. The count
    /// stops where it passes the budget, possibly within a state's edges: unless `whole`,
    /// the figures are a lower bound, what the count had reached in state `measured`
    /// (from 1) of the `states`.
    #[error("the DFA's output has {}, more than the budget max_output = {limit}: {}", output_text(*edges, *literals, *measured, *states, *whole), output_fix(*form))]
    OutputTooLarge {
        /// Merged edges counted.
        edges: u64,
        /// Literals of their guards counted.
        literals: u64,
        /// The budget of entries (edges plus literals).
        limit: u64,
        /// The state the count stopped in (from 1; `states` where it went through).
        measured: usize,
        /// The automaton's states.
        states: usize,
        /// Whether the figures are the whole export's.
        whole: bool,
        /// The form of the guards counted.
        form: crate::GuardForm,
    },
    /// Too many atomic propositions for the requested alphabet.
    #[error("the formula has {n_aps} atomic propositions, more than {limit} for {what}: {fix}")]
    TooManyAps {
        /// Number of distinct APs.
        n_aps: usize,
        /// The limit.
        limit: usize,
        /// What the limit is for.
        what: String,
        /// How to get under it.
        fix: String,
    },
    /// A restricted alphabet with no letters.
    #[error("the restricted alphabet is empty: give at least one label set")]
    EmptyAlphabet,
    /// Parts handed to [`crate::Dfa::from_parts`] that do not form a valid DFA.
    #[error("invalid DFA: {reason}")]
    InvalidDfa {
        /// What is wrong.
        reason: String,
    },
}

fn at_opt(span: &Option<Range<usize>>) -> String {
    match span {
        Some(s) => format!("at {} ", s.start),
        None => String::new(),
    }
}

/// The size of an export in [`LtlError::OutputTooLarge`]: all of it, or what the count
/// had reached where it stopped.
fn output_text(edges: u64, literals: u64, measured: usize, states: usize, whole: bool) -> String {
    let entries = edges.saturating_add(literals);
    if whole {
        format!("{edges} edges with {literals} guard literals, {entries} entries")
    } else {
        format!(
            "at least {edges} edges with {literals} guard literals, {entries} entries (counting \
             stopped in state {measured} of {states})"
        )
    }
}

/// How to get an export of guards in `form` under its budget.
fn output_fix(form: crate::GuardForm) -> &'static str {
    match form {
        crate::GuardForm::Sop => {
            "raise it (`--max-output`), try factored guards (`--guards factored`, far shorter \
             for some formulas whose sums of products are long), or simplify the formula"
        }
        crate::GuardForm::Factored => "raise it (`--max-output`) or simplify the formula",
    }
}

/// `bytes` for a message: `16 bytes`, `4 KiB`, `390.6 MiB`, `2 GiB` (binary units, one
/// decimal unless the value is whole).
fn bytes_text(bytes: u128) -> String {
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    if bytes < 1024 {
        return format!("{bytes} bytes");
    }
    let mut unit = 0;
    let mut scale: u128 = 1024;
    while unit + 1 < UNITS.len() && bytes >= scale * 1024 {
        scale *= 1024;
        unit += 1;
    }
    if bytes % scale == 0 {
        format!("{} {}", bytes / scale, UNITS[unit])
    } else {
        format!("{:.1} {}", bytes as f64 / scale as f64, UNITS[unit])
    }
}

impl LtlError {
    /// The byte span of the input the error points at, if it has one.
    pub fn span(&self) -> Option<Range<usize>> {
        self.clone().span_mut().cloned()
    }

    /// The error's span, where it has one, for changing it in place.
    fn span_mut(&mut self) -> Option<&mut Range<usize>> {
        match self {
            LtlError::UnknownToken { span, .. }
            | LtlError::UnterminatedString { span }
            | LtlError::MissingOperand { span, .. }
            | LtlError::ExpectedFormula { span, .. }
            | LtlError::UnclosedParen { span }
            | LtlError::UnmatchedParen { span }
            | LtlError::UnexpectedToken { span, .. }
            | LtlError::TooDeep { span, .. }
            | LtlError::BadConstant { span, .. } => Some(span),
            LtlError::NotCoSafe { span, .. } => span.as_mut(),
            LtlError::TooManyStates { .. }
            | LtlError::TooManySuccessors { .. }
            | LtlError::TooMuchWork { .. }
            | LtlError::TooManyEntries { .. }
            | LtlError::OutputTooLarge { .. }
            | LtlError::TooManyAps { .. }
            | LtlError::EmptyAlphabet
            | LtlError::InvalidDfa { .. } => None,
        }
    }

    /// Whether this is a wrong formula ([`ErrorKind::BadFormula`]) or a construction that
    /// stopped at its budget ([`ErrorKind::FailedRun`], [`LtlError::is_budget`]).
    pub fn kind(&self) -> ErrorKind {
        if self.is_budget() { ErrorKind::FailedRun } else { ErrorKind::BadFormula }
    }

    /// Whether the construction stopped at its budget ([`crate::BuildOptions`]), or an
    /// export at its own ([`crate::Dfa::check_export`]): a run that needs a larger
    /// budget, not a wrong formula.
    pub fn is_budget(&self) -> bool {
        matches!(
            self,
            LtlError::TooManyStates { .. }
                | LtlError::TooManySuccessors { .. }
                | LtlError::TooMuchWork { .. }
                | LtlError::TooManyEntries { .. }
                | LtlError::OutputTooLarge { .. }
        )
    }

    /// The same error with its span (if any) replaced by `f(span)`.
    fn with_span(&self, f: impl Fn(&Range<usize>) -> Range<usize>) -> LtlError {
        let mut e = self.clone();
        if let Some(span) = e.span_mut() {
            *span = f(span);
        }
        e
    }

    /// The message, then (when the error has a span) the input's line holding the start
    /// of the span and a caret line under the span:
    ///
    /// ```text
    /// expected a formula after 'U' at 3
    ///   a U
    ///      ^
    /// ```
    ///
    /// Offsets in the message are character offsets into `input` here (the `Display` of
    /// the error alone gives byte offsets). At most [`MAX_ECHO`] characters of the line
    /// are shown, a window around the span marked with `…` where it is cut. The caret line
    /// copies the tabs of the line before the span and gives a wide character (CJK,
    /// emoji) two columns and a combining mark none, so the carets stand under the span in
    /// a terminal.
    pub fn render(&self, input: &str) -> String {
        let Some(span) = self.span() else {
            return self.to_string();
        };
        let start = floor_boundary(input, span.start);
        let end = floor_boundary(input, span.end.clamp(start, input.len()));
        let chars_before = |b: usize| input[..b].chars().count();
        let mut out =
            self.with_span(|_| chars_before(start)..chars_before(end.max(start))).to_string();
        let line_start = input[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = input[line_start..].find('\n').map_or(input.len(), |i| line_start + i);
        let line: Vec<char> = input[line_start..line_end].chars().collect();
        let col = input[line_start..start].chars().count();
        let col_end = input[line_start..end.min(line_end).max(start)].chars().count();
        // A window of at most MAX_ECHO characters holding the start of the span.
        let (w0, w1) = if line.len() <= MAX_ECHO {
            (0, line.len())
        } else {
            let w0 = col.saturating_sub(MAX_ECHO / 4).min(line.len() - MAX_ECHO);
            (w0, w0 + MAX_ECHO)
        };
        let (cut_left, cut_right) = (w0 > 0, w1 < line.len());
        out.push_str("\n  ");
        if cut_left {
            out.push('…');
        }
        out.extend(&line[w0..w1]);
        if cut_right {
            out.push('…');
        }
        out.push_str("\n  ");
        if cut_left {
            out.push(' ');
        }
        for &c in &line[w0..col.max(w0)] {
            if c == '\t' {
                out.push('\t');
            } else {
                out.extend(std::iter::repeat_n(' ', char_width(c)));
            }
        }
        let width: usize = line[col.min(w1)..col_end.min(w1)].iter().map(|&c| char_width(c)).sum();
        out.push_str(&"^".repeat(width.max(1)));
        out
    }
}

/// Most characters of the input's line that [`LtlError::render`] shows.
pub const MAX_ECHO: usize = 100;

/// Columns a character takes in a terminal: 0 for combining marks and zero-width
/// characters, 2 for East Asian wide and fullwidth characters and emoji, else 1.
fn char_width(c: char) -> usize {
    match c as u32 {
        0x0300..=0x036F | 0x200B..=0x200F | 0xFE00..=0xFE0F => 0,
        0x1100..=0x115F
        | 0x2E80..=0x303E
        | 0x3041..=0x33FF
        | 0x3400..=0x4DBF
        | 0x4E00..=0x9FFF
        | 0xA000..=0xA4CF
        | 0xAC00..=0xD7A3
        | 0xF900..=0xFAFF
        | 0xFE30..=0xFE4F
        | 0xFF00..=0xFF60
        | 0xFFE0..=0xFFE6
        | 0x1F300..=0x1F64F
        | 0x1F900..=0x1F9FF
        | 0x20000..=0x3FFFD => 2,
        _ => 1,
    }
}

/// `text`, or its first `MAX_ECHO` characters and `…` when it is longer.
pub(crate) fn shorten(text: String) -> String {
    if text.chars().count() <= MAX_ECHO {
        return text;
    }
    let mut s: String = text.chars().take(MAX_ECHO).collect();
    s.push('…');
    s
}

fn floor_boundary(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}
