//! The convex hull of a 2-D point set (the projection's planar case, the
//! pictures' outlines).

use super::predicates::{self, Sign};

/// Convex hull of 2-D points (indices, counter-clockwise; Andrew's
/// monotone chain), orientation decided exactly; duplicate and collinear
/// points dropped.
pub fn hull2(p: &[[f64; 2]]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..p.len()).collect();
    idx.sort_by(|&a, &b| {
        p[a][0]
            .total_cmp(&p[b][0])
            .then(p[a][1].total_cmp(&p[b][1]))
    });
    idx.dedup_by(|a, b| p[*a] == p[*b]);
    if idx.len() < 3 {
        return idx;
    }
    let mut lower: Vec<usize> = Vec::new();
    for &i in &idx {
        while lower.len() >= 2
            && predicates::orient2(p[lower[lower.len() - 2]], p[lower[lower.len() - 1]], p[i])
                != Sign::Positive
        {
            lower.pop();
        }
        lower.push(i);
    }
    let mut upper: Vec<usize> = Vec::new();
    for &i in idx.iter().rev() {
        while upper.len() >= 2
            && predicates::orient2(p[upper[upper.len() - 2]], p[upper[upper.len() - 1]], p[i])
                != Sign::Positive
        {
            upper.pop();
        }
        upper.push(i);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}
