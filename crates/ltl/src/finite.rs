//! The end of a finite trace ([`crate::Semantics::Finite`]): which obligations hold on
//! the empty remainder, the test that makes a progressed state accepting.
//!
//! A state of the LTLf automaton is the obligation `ψ` that the rest `u` of the trace
//! must meet after the letters read so far, and `u` may be empty: the trace may end
//! here. Progression guarantees, for a letter `a` and any rest `u` (empty or not),
//!
//! ```text
//!   a·u ⊨ φ   iff   u ⊨' prog(φ, a)
//! ```
//!
//! where `⊨'` is LTLf on the non-empty `u` and, on the empty `u`, the value of an atom at
//! the end of the trace, [`holds_at_end`]: propositions, `X φ`, `F φ`, `φ U ψ`, `φ M ψ`
//! false (they need a position), `WX φ`, `G φ`, `φ R ψ`, `φ W ψ` true (they ask nothing
//! of positions that do not exist), `&` and `|` as usual. So the trace `a₀…aₙ` satisfies
//! φ iff its last state holds at the end, which is the acceptance.
//!
//! Two obligations of the rest are not LTLf formulas of a position, and get atoms of
//! their own ([`add_end_atoms`]): [`NOT_EMPTY`], "the rest has a position", in
//! `prog(X φ) = φ ∧ NOT_EMPTY`, and [`EMPTY`], "the trace ends here", in
//! `prog(WX φ) = φ ∨ EMPTY`. They are the unsimplified nodes `F true` and `G false`,
//! whose progression (`prog(F true) = true`, `prog(G false) = false`) and end value
//! (false, true) are exactly theirs; at a position they would be `true` and `false`, which
//! is what the arena's simplification makes of the formulas `F true` and `G false` that a
//! user writes.
//!
//! ## Reference
//! G. De Giacomo and M. Y. Vardi, "Linear temporal logic and linear dynamic logic on
//! finite traces", IJCAI 2013: LTLf, and the end-of-trace test of its automata.

use crate::arena::{Arena, FALSE, Id, Node, TRUE};
use crate::progress::Dnf;

/// The atom "the rest of the trace is not empty" (the raw node `F true`), in an arena of
/// [`crate::Semantics::Finite`] only.
pub(crate) const NOT_EMPTY: Id = 2;
/// The atom "the trace has ended" (the raw node `G false`), in an arena of
/// [`crate::Semantics::Finite`] only.
pub(crate) const EMPTY: Id = 3;

/// Adds [`NOT_EMPTY`] and [`EMPTY`] to a new arena (after `true` and `false`).
pub(crate) fn add_end_atoms(arena: &mut Arena) {
    let not_empty = arena.mk(Node::F(TRUE), None);
    let empty = arena.mk(Node::G(FALSE), None);
    debug_assert_eq!((not_empty, empty), (NOT_EMPTY, EMPTY));
}

/// Whether the atom (or constant) `node` holds on the empty rest of a trace.
pub(crate) fn holds_at_end(node: &Node) -> bool {
    match node {
        Node::True | Node::WX(_) | Node::G(_) | Node::R(..) | Node::W(..) => true,
        Node::False | Node::Lit(..) | Node::X(_) | Node::F(_) | Node::U(..) | Node::M(..) => false,
        // Never an atom of a state's DNF, which flattens `&` and `|`.
        Node::And(_) | Node::Or(_) => false,
    }
}

/// Whether the state `d` (a DNF over atoms) holds on the empty rest of a trace: some
/// cube all of whose atoms do. The empty DNF (`false`) does not; `true` does.
pub(crate) fn dnf_holds_at_end(arena: &Arena, d: &Dnf) -> bool {
    d.iter().any(|c| c.iter().all(|&a| holds_at_end(&arena.nodes[a as usize])))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Semantics;

    #[test]
    fn the_end_atoms_are_the_raw_f_true_and_g_false() {
        let a = Arena::new(vec!["p".to_string()], Semantics::Finite);
        assert_eq!(a.show(NOT_EMPTY), "F true");
        assert_eq!(a.show(EMPTY), "G false");
        assert!(!holds_at_end(&a.nodes[NOT_EMPTY as usize]));
        assert!(holds_at_end(&a.nodes[EMPTY as usize]));
        assert!(dnf_holds_at_end(&a, &vec![vec![]]));
        assert!(!dnf_holds_at_end(&a, &vec![]));
        assert!(dnf_holds_at_end(&a, &vec![vec![NOT_EMPTY], vec![EMPTY]]));
        // A co-safe arena has neither.
        assert_eq!(Arena::new(vec![], Semantics::CoSafe).nodes.len(), 2);
    }
}
