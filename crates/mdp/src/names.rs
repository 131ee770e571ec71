//! [`Names`]: the names of an MDP's states, packed into one string.
//!
//! A product at N = 1000 has 4.6 M states, each named `"<cell>,q<k>"`. As a `Vec<String>`
//! every name cost a 24-byte header and an allocation of its own (32 bytes at least in
//! glibc's allocator), about 56 bytes for a 13-byte name: 250 MB of a 6 GB evaluation.
//! Packed, a name costs its bytes and one offset.
//!
//! ```text
//!  text: "c0_0,q0c0_1,q0c0_2,q0…"
//!  end:  [6, 12, 18, …]          name i = text[end[i-1]..end[i]]  (end[-1] = 0)
//! ```

use std::fmt;

/// A list of names, packed: `names[i]` is a `&str`.
#[derive(Clone, Default, PartialEq, Eq)]
pub struct Names {
    text: String,
    end: Vec<usize>,
}

impl Names {
    /// No names, with room for `n` of `bytes` bytes in all.
    pub fn with_capacity(n: usize, bytes: usize) -> Self {
        Names { text: String::with_capacity(bytes), end: Vec::with_capacity(n) }
    }

    /// Appends `name`.
    pub fn push(&mut self, name: &str) {
        self.text.push_str(name);
        self.end.push(self.text.len());
    }

    /// Appends the name `args` formats, written straight into the packed text.
    pub fn push_fmt(&mut self, args: fmt::Arguments<'_>) {
        // Writing into a String cannot fail.
        let _ = fmt::Write::write_fmt(&mut self.text, args);
        self.end.push(self.text.len());
    }

    /// Number of names.
    pub fn len(&self) -> usize {
        self.end.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.end.is_empty()
    }

    /// Name `i`, if there are more than `i`.
    pub fn get(&self, i: usize) -> Option<&str> {
        (i < self.len()).then(|| &self[i])
    }

    /// The names in order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        (0..self.len()).map(|i| &self[i])
    }

    /// The names as owned strings.
    pub fn to_vec(&self) -> Vec<String> {
        self.iter().map(str::to_owned).collect()
    }

    /// Gives back the room the appends left over.
    pub fn shrink_to_fit(&mut self) {
        self.text.shrink_to_fit();
        self.end.shrink_to_fit();
    }
}

impl std::ops::Index<usize> for Names {
    type Output = str;

    /// Name `i`; panics where there are not more than `i`, as a slice index does.
    fn index(&self, i: usize) -> &str {
        let start = if i == 0 { 0 } else { self.end[i - 1] };
        &self.text[start..self.end[i]]
    }
}

impl<S: AsRef<str>> FromIterator<S> for Names {
    fn from_iter<I: IntoIterator<Item = S>>(iter: I) -> Self {
        let mut names = Names::default();
        for s in iter {
            names.push(s.as_ref());
        }
        names.shrink_to_fit();
        names
    }
}

impl From<Vec<String>> for Names {
    fn from(v: Vec<String>) -> Self {
        v.into_iter().collect()
    }
}

impl fmt::Debug for Names {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::Names;

    #[test]
    fn packed_names_read_back_as_pushed() {
        let mut n = Names::with_capacity(3, 8);
        n.push("s0");
        n.push("");
        n.push_fmt(format_args!("{},q{}", "c1_2", 3));
        assert_eq!(n.len(), 3);
        assert_eq!((&n[0], &n[1], &n[2]), ("s0", "", "c1_2,q3"));
        assert_eq!(n.get(3), None);
        assert_eq!(n.to_vec(), vec!["s0", "", "c1_2,q3"]);
        assert_eq!(Names::from(n.to_vec()), n);
        assert_eq!(format!("{n:?}"), r#"["s0", "", "c1_2,q3"]"#);
        assert!(Names::default().is_empty());
    }
}
