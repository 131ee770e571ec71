//! Guards: the set of letters of one edge as a small sum of products over APs, by the
//! Minato–Morreale irredundant sum-of-products (ISOP) on truth tables with don't-cares.
//!
//! ## Reference
//! S. Minato, "Fast generation of prime-irredundant covers from binary decision
//! diagrams", IEICE Trans. Fundamentals E76-A (1993); E. Morreale, "Recursive operators
//! for prime implicant and irredundant normal form determination", IEEE Trans. Computers
//! C-19 (1970).

use crate::formula::write_ap;

/// A product term: (AP index, polarity) pairs sorted by AP index; empty means `true`.
pub(crate) type Cube = Vec<(usize, bool)>;

/// Largest number of variables handed to ISOP; above it guards are sums of minterms.
pub(crate) const MAX_ISOP_VARS: usize = 16;

/// An irredundant cover of a function over `vars` (AP indices; truth-table index bit `i`
/// is `vars[i]`): every `on` entry is covered, nothing outside `upper` is.
pub(crate) fn cover(vars: &[usize], on: &[bool], upper: &[bool]) -> Vec<Cube> {
    if vars.len() > MAX_ISOP_VARS {
        return (0..on.len())
            .filter(|&c| on[c])
            .map(|c| vars.iter().enumerate().map(|(i, &v)| (v, (c >> i) & 1 == 1)).collect())
            .collect();
    }
    let (local, _) = isop(on, upper, vars.len());
    let mut cubes: Vec<Cube> = local
        .into_iter()
        .map(|c| {
            let mut c: Cube = c.into_iter().map(|(i, pol)| (vars[i], pol)).collect();
            c.sort_unstable();
            c
        })
        .collect();
    cubes.sort_unstable_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
    cubes
}

/// ISOP of the interval [on, upper] over `n` variables: the cubes and their truth table.
fn isop(on: &[bool], upper: &[bool], n: usize) -> (Vec<Cube>, Vec<bool>) {
    if !on.iter().any(|&b| b) {
        return (Vec::new(), vec![false; on.len()]);
    }
    if upper.iter().all(|&b| b) {
        return (vec![Vec::new()], vec![true; on.len()]);
    }
    // n ≥ 1 here: with no variable, `on` is a single entry that is true, and then
    // `upper` (which contains it) is all true.
    let v = n - 1;
    let h = on.len() / 2;
    let (l0, l1) = on.split_at(h);
    let (u0, u1) = upper.split_at(h);
    let a0: Vec<bool> = (0..h).map(|i| l0[i] && !u1[i]).collect();
    let a1: Vec<bool> = (0..h).map(|i| l1[i] && !u0[i]).collect();
    let (c0, t0) = isop(&a0, u0, v);
    let (c1, t1) = isop(&a1, u1, v);
    let rest: Vec<bool> = (0..h).map(|i| (l0[i] && !t0[i]) || (l1[i] && !t1[i])).collect();
    let both: Vec<bool> = (0..h).map(|i| u0[i] && u1[i]).collect();
    let (cs, ts) = isop(&rest, &both, v);
    let mut cubes = Vec::with_capacity(c0.len() + c1.len() + cs.len());
    cubes.extend(c0.into_iter().map(|mut c| {
        c.push((v, false));
        c
    }));
    cubes.extend(c1.into_iter().map(|mut c| {
        c.push((v, true));
        c
    }));
    cubes.extend(cs);
    let mut tt = Vec::with_capacity(on.len());
    tt.extend((0..h).map(|i| t0[i] || ts[i]));
    tt.extend((0..h).map(|i| t1[i] || ts[i]));
    (cubes, tt)
}

/// A cover in the crate's guard syntax: `!`, `&`, `|`, parentheses, AP names (quoted
/// where not identifiers), `true` (and `false` for an empty cover).
pub(crate) fn show(cubes: &[Cube], aps: &[String]) -> String {
    show_with(cubes, " | ", " & ", "true", "false", |out, i| {
        let _ = write_ap(out, &aps[i]);
    })
}

/// A cover as an HOA label: AP indices, `!`, `&`, `|`, `t`, `f`.
pub(crate) fn show_hoa(cubes: &[Cube]) -> String {
    show_with(cubes, " | ", "&", "t", "f", |out, i| {
        out.push_str(&i.to_string());
    })
}

fn show_with(
    cubes: &[Cube],
    or: &str,
    and: &str,
    t: &str,
    f: &str,
    ap: impl Fn(&mut String, usize),
) -> String {
    if cubes.is_empty() {
        return f.to_string();
    }
    let mut out = String::new();
    for (k, c) in cubes.iter().enumerate() {
        if k > 0 {
            out.push_str(or);
        }
        if c.is_empty() {
            out.push_str(t);
            continue;
        }
        let paren = cubes.len() > 1 && c.len() > 1;
        if paren {
            out.push('(');
        }
        for (j, &(i, pol)) in c.iter().enumerate() {
            if j > 0 {
                out.push_str(and);
            }
            if !pol {
                out.push('!');
            }
            ap(&mut out, i);
        }
        if paren {
            out.push(')');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(n: usize, on: &[usize], dc: &[usize], expect: &str) {
        let aps: Vec<String> = (0..n).map(|i| format!("p{i}")).collect();
        let vars: Vec<usize> = (0..n).collect();
        let mut on_t = vec![false; 1 << n];
        let mut up_t = vec![false; 1 << n];
        for &i in on {
            on_t[i] = true;
            up_t[i] = true;
        }
        for &i in dc {
            up_t[i] = true;
        }
        assert_eq!(show(&cover(&vars, &on_t, &up_t), &aps), expect);
    }

    #[test]
    fn covers_are_small_and_use_dont_cares() {
        check(2, &[1, 3], &[], "p0");
        check(2, &[0, 1, 2, 3], &[], "true");
        check(2, &[1, 2], &[], "(!p0 & p1) | (p0 & !p1)");
        check(2, &[1, 2, 3], &[], "p0 | p1");
        check(3, &[7], &[3, 5, 1], "p0");
        check(2, &[0], &[], "!p0 & !p1");
    }
}
