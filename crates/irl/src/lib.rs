//! Inverse reinforcement learning with side information: features (Table 1 and the
//! automatic ones), the objectives J_mle (Eq. 4) and J_side (Eq. 6), optimisers, and the
//! paper's three cases.
