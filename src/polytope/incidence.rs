//! A polytope's vertex-facet incidence in one flat list.
//!
//! Why not `Vec<Vec<usize>>`: one allocation per vertex was half of a 3-D
//! solve's allocations (52 of 99 on ANYmal B, case b17) and a buffer a
//! reused polytope could not keep; here two vectors hold every vertex's
//! list, and clearing keeps their capacity.

use std::ops::Index;

/// Per vertex, the facets it lies on (sorted indices), as compressed rows.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Incidence {
    /// `start[v]..start[v + 1]` is vertex `v`'s range of `facets`; empty
    /// when there are no vertices.
    start: Vec<usize>,
    facets: Vec<usize>,
}

impl Incidence {
    /// No vertices.
    pub fn new() -> Self {
        Incidence::default()
    }

    /// Room for `vertices` more lists of `entries` more indices in all.
    pub fn reserve(&mut self, vertices: usize, entries: usize) {
        self.start.reserve(vertices + 1);
        self.facets.reserve(entries);
    }

    /// Make the lists `counts[v]` long (filled by [`Incidence::set`]),
    /// reusing the memory.
    pub fn reset_with_counts(&mut self, counts: impl IntoIterator<Item = usize>) {
        self.start.clear();
        self.start.push(0);
        let mut total = 0;
        for c in counts {
            total += c;
            self.start.push(total);
        }
        self.facets.clear();
        self.facets.resize(total, 0);
    }

    /// Entry `slot` of vertex `v`'s list (sized by
    /// [`Incidence::reset_with_counts`]).
    pub fn set(&mut self, v: usize, slot: usize, facet: usize) {
        self.facets[self.start[v] + slot] = facet;
    }

    /// Make `self` a copy of `other`, reusing its memory.
    pub fn copy_from(&mut self, other: &Incidence) {
        self.start.clone_from(&other.start);
        self.facets.clone_from(&other.facets);
    }

    /// Remove every list (the memory stays).
    pub fn clear(&mut self) {
        self.start.clear();
        self.facets.clear();
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Total number of (vertex, facet) pairs.
    pub fn entries(&self) -> usize {
        self.facets.len()
    }

    /// Append a vertex with these facets (the caller keeps them sorted).
    pub fn push(&mut self, facets: impl IntoIterator<Item = usize>) {
        if self.start.is_empty() {
            self.start.push(0);
        }
        self.facets.extend(facets);
        self.start.push(self.facets.len());
    }

    /// Vertex `v`'s facets, `None` past the last vertex.
    pub fn get(&self, v: usize) -> Option<&[usize]> {
        let (a, b) = (*self.start.get(v)?, *self.start.get(v + 1)?);
        self.facets.get(a..b)
    }

    /// Every vertex's facets, in vertex order.
    pub fn iter(&self) -> Lists<'_> {
        Lists { inc: self, next: 0 }
    }

    /// Remove vertex `v`'s list (later vertices move down by one).
    pub fn remove(&mut self, v: usize) {
        let (a, b) = (self.start[v], self.start[v + 1]);
        self.facets.drain(a..b);
        self.start.remove(v + 1);
        for s in &mut self.start[v + 1..] {
            *s -= b - a;
        }
    }
}

/// The lists of an [`Incidence`], in vertex order.
#[derive(Debug, Clone)]
pub struct Lists<'a> {
    inc: &'a Incidence,
    next: usize,
}

impl<'a> Iterator for Lists<'a> {
    type Item = &'a [usize];

    fn next(&mut self) -> Option<&'a [usize]> {
        let l = self.inc.get(self.next)?;
        self.next += 1;
        Some(l)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.inc.len().saturating_sub(self.next);
        (n, Some(n))
    }
}

impl ExactSizeIterator for Lists<'_> {}

impl<'a> IntoIterator for &'a Incidence {
    type Item = &'a [usize];
    type IntoIter = Lists<'a>;

    fn into_iter(self) -> Lists<'a> {
        self.iter()
    }
}

impl Index<usize> for Incidence {
    type Output = [usize];

    /// Vertex `v`'s facets; panics past the last vertex, as a slice does.
    fn index(&self, v: usize) -> &[usize] {
        &self.facets[self.start[v]..self.start[v + 1]]
    }
}

impl<L: AsRef<[usize]>> FromIterator<L> for Incidence {
    fn from_iter<I: IntoIterator<Item = L>>(lists: I) -> Self {
        let mut inc = Incidence::new();
        for l in lists {
            inc.push(l.as_ref().iter().copied());
        }
        inc
    }
}

impl From<Vec<Vec<usize>>> for Incidence {
    fn from(lists: Vec<Vec<usize>>) -> Self {
        lists.into_iter().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_round_trip_and_edit() {
        let lists = vec![vec![0, 2], vec![], vec![1, 2, 3]];
        let mut inc = Incidence::from(lists.clone());
        assert_eq!(inc.len(), 3);
        assert_eq!(inc.entries(), 5);
        assert_eq!(
            inc.iter().collect::<Vec<_>>(),
            vec![&[0, 2][..], &[], &[1, 2, 3]]
        );
        assert_eq!(&inc[2], &[1, 2, 3]);
        assert_eq!(inc.get(3), None);
        inc.remove(0);
        assert_eq!(inc.iter().collect::<Vec<_>>(), vec![&[][..], &[1, 2, 3]]);
        inc.push([4, 5]);
        assert_eq!(&inc[2], &[4, 5]);
        let cap = (inc.start.capacity(), inc.facets.capacity());
        inc.clear();
        assert!(inc.is_empty() && inc.iter().next().is_none());
        assert_eq!((inc.start.capacity(), inc.facets.capacity()), cap);
        assert_eq!(Incidence::new().len(), 0);
    }
}
