//! The one number CDF a mixture is sampled from: the components' sampled densities, weighted
//! by their number fractions, on the union of their nodes.
//!
//! Each tabulated component is drawn (`number_cdf.rs`) from a density linear inside each of
//! its intervals. On the union of every component's nodes each interval lies inside one
//! interval of every component, so the weighted sum of the components' densities is linear
//! there too: the combined table, inverted by the same exact formula, draws from exactly
//! the mixture of the distributions the components draw from (to rounding). Each interval's
//! mass is the trapezoid of that linear density, exact. A monodisperse component is a point
//! mass: an interval of zero width at its diameter, whose step of the CDF always returns it.
//! The CDF is a running sum of nonnegative masses, so `sample` stays nondecreasing in `u`.
//!
//! Size: the sum of the components' nodes (about 8,000 each) plus two per point mass.

use super::number_cdf::Table;

/// One component with a positive number fraction, as the combined table needs it.
pub(super) enum Part<'a> {
    /// A point mass at this diameter, micrometres.
    Atom(f64),
    /// A tabulated component.
    Table(&'a Table),
}

/// The combined table of `parts`, each with its number fraction (`> 0`, summing to 1).
/// `None` when the parts hold no finite positive mass (not for valid components).
pub(super) fn combined_table(parts: &[(Part<'_>, f64)]) -> Option<Table> {
    let mut nodes: Vec<f64> = Vec::new();
    let mut atoms: Vec<(f64, f64)> = Vec::new();
    for (part, n) in parts {
        match part {
            Part::Atom(d) => {
                nodes.push(*d);
                atoms.push((*d, *n));
            }
            Part::Table(t) => nodes.extend_from_slice(t.nodes()),
        }
    }
    nodes.sort_by(f64::total_cmp);
    nodes.dedup();
    atoms.sort_by(|a, b| a.0.total_cmp(&b.0));
    let tables: Vec<(&Table, f64)> = parts
        .iter()
        .filter_map(|(p, n)| match p {
            Part::Table(t) => Some((*t, *n)),
            Part::Atom(_) => None,
        })
        .collect();
    // Each table's current interval: the last whose start is at or below the interval
    // being filled (the nodes only grow, so it only moves forward).
    let mut at: Vec<usize> = vec![0; tables.len()];
    let cap = nodes.len() + 2 * atoms.len();
    let (mut d, mut mass) = (Vec::with_capacity(cap), Vec::with_capacity(cap));
    let (mut f_lo, mut f_hi) = (Vec::with_capacity(cap), Vec::with_capacity(cap));
    let mut next_atom = 0;
    d.push(nodes[0]);
    for j in 0..nodes.len() {
        let x0 = nodes[j];
        // The point masses at this node: an interval of zero width (uniform by convention;
        // its density is never used).
        let mut m = 0.0;
        while next_atom < atoms.len() && atoms[next_atom].0 == x0 {
            m += atoms[next_atom].1;
            next_atom += 1;
        }
        if m > 0.0 {
            d.push(x0);
            mass.push(m);
            f_lo.push(1.0);
            f_hi.push(1.0);
        }
        let Some(&x1) = nodes.get(j + 1) else { break };
        let (mut a, mut b) = (0.0, 0.0);
        for (k, &(t, n)) in tables.iter().enumerate() {
            let tn = t.nodes();
            let last = tn.len() - 1;
            if x1 <= tn[0] || x0 >= tn[last] {
                continue;
            }
            while at[k] + 1 < last && tn[at[k] + 1] <= x0 {
                at[k] += 1;
            }
            a += n * t.sampled_density(at[k], x0);
            b += n * t.sampled_density(at[k], x1);
        }
        d.push(x1);
        mass.push(0.5 * (a + b) * (x1 - x0));
        f_lo.push(a);
        f_hi.push(b);
    }
    Table::from_intervals(d, &mass, f_lo, f_hi)
}
