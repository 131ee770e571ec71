//! The linear systems of the method: the softmax Q fixed point (paper Eq. 3) in V-form,
//! dQ/dθ (Eq. 7 and the exact derivative), the satisfaction probability ȳ (Eq. 5) and
//! dȳ/dθ (Eq. 9, corrected), with faer's sparse LU and with iterative methods.
//!
//! Architecture invariant: this crate does no I/O.
