//! The columns a sweep's figures may draw: a column of `results.csv` as it is, the norm of a
//! vector column (`target.omega_deg|norm` from `target.omega_deg[0..3]`), or an outcome
//! indicator (`status:detumbled`: 1 where the case's status is `detumbled`, else 0), whose mean
//! over a grid point or a bin is the share of cases with that outcome. And the binning of a
//! dispersed (continuous) axis into equal-width bins.

/// A figure column resolved against the header of `results.csv`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FigureColumn {
    /// A column as it is (its index in the header).
    Plain(usize),
    /// The Euclidean norm of the columns `NAME[0]`, `NAME[1]`, ... (their indices).
    Norm(Vec<usize>),
    /// 1 where the `status` column (its index) equals the given status, 0 elsewhere.
    StatusIs(usize, String),
}

/// The suffix that asks for a vector column's norm.
pub const NORM_SUFFIX: &str = "|norm";

/// The prefix that asks for an outcome indicator.
pub const STATUS_PREFIX: &str = "status:";

impl FigureColumn {
    /// Resolves `name` against `header`: an exact column, `NAME|norm` or `status:VALUE`;
    /// `None` when it names none of these.
    pub fn resolve(header: &[String], name: &str) -> Option<FigureColumn> {
        if let Some(k) = header.iter().position(|h| h == name) {
            return Some(FigureColumn::Plain(k));
        }
        if let Some(base) = name.strip_suffix(NORM_SUFFIX) {
            let parts: Vec<usize> =
                (0..).map_while(|i| header.iter().position(|h| *h == format!("{base}[{i}]"))).collect();
            return (!parts.is_empty()).then_some(FigureColumn::Norm(parts));
        }
        if let Some(value) = name.strip_prefix(STATUS_PREFIX) {
            let k = header.iter().position(|h| h == "status")?;
            return (!value.is_empty()).then(|| FigureColumn::StatusIs(k, value.to_string()));
        }
        None
    }

    /// The column's value in `row` (NaN where a cell is empty or not a number).
    pub fn value(&self, row: &[String]) -> f64 {
        let num = |k: usize| row.get(k).and_then(|s| s.parse::<f64>().ok()).unwrap_or(f64::NAN);
        match self {
            FigureColumn::Plain(k) => num(*k),
            FigureColumn::Norm(ks) => ks.iter().map(|&k| num(k).powi(2)).sum::<f64>().sqrt(),
            FigureColumn::StatusIs(k, v) => match row.get(*k) {
                Some(s) if s == v => 1.0,
                Some(_) => 0.0,
                None => f64::NAN,
            },
        }
    }
}

/// Bins `points` (x, y) into `bins` equal-width bins of x over its finite range and returns
/// (bin centre, mean of the finite y in the bin), skipping empty bins; points with a non-finite
/// x are dropped. One bin (or all x equal) gives the overall mean at the mean x's bin centre.
pub fn binned_means(points: &[(f64, f64)], bins: usize) -> Vec<(f64, f64)> {
    let xs = points.iter().map(|p| p.0).filter(|x| x.is_finite());
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    // no finite x leaves lo = inf > hi = -inf (NaN is filtered out above)
    if lo > hi || bins == 0 {
        return Vec::new();
    }
    let width = (hi - lo) / bins as f64;
    let mut acc = vec![(0.0, 0usize); bins];
    let mut any = vec![false; bins];
    for &(x, y) in points.iter().filter(|p| p.0.is_finite()) {
        let b = if width > 0.0 { (((x - lo) / width) as usize).min(bins - 1) } else { 0 };
        any[b] = true;
        if y.is_finite() {
            acc[b].0 += y;
            acc[b].1 += 1;
        }
    }
    (0..bins)
        .filter(|&b| any[b])
        .map(|b| {
            let centre = if width > 0.0 { lo + (b as f64 + 0.5) * width } else { lo };
            let (s, n) = acc[b];
            (centre, if n > 0 { s / n as f64 } else { f64::NAN })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(names: &[&str]) -> Vec<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn resolves_plain_norm_and_status() {
        let h = header(&["id", "w[0]", "w[1]", "w[2]", "status", "t"]);
        assert_eq!(FigureColumn::resolve(&h, "t"), Some(FigureColumn::Plain(5)));
        assert_eq!(FigureColumn::resolve(&h, "w|norm"), Some(FigureColumn::Norm(vec![1, 2, 3])));
        assert_eq!(FigureColumn::resolve(&h, "status:detumbled"), Some(FigureColumn::StatusIs(4, "detumbled".into())));
        assert_eq!(FigureColumn::resolve(&h, "v|norm"), None);
        assert_eq!(FigureColumn::resolve(&h, "status:"), None);
        assert_eq!(FigureColumn::resolve(&h, "nope"), None);
        let row = header(&["0", "3", "-4", "12", "detumbled", ""]);
        // 3-4-12: norm 13
        assert_eq!(FigureColumn::Norm(vec![1, 2, 3]).value(&row), 13.0);
        assert_eq!(FigureColumn::StatusIs(4, "detumbled".into()).value(&row), 1.0);
        assert_eq!(FigureColumn::StatusIs(4, "diverged".into()).value(&row), 0.0);
        assert!(FigureColumn::Plain(5).value(&row).is_nan());
    }

    #[test]
    fn bins_average_within_equal_widths() {
        // x in [0, 4], two bins [0, 2) and [2, 4]; the maximum falls in the last bin
        let pts = [(0.0, 1.0), (1.0, 3.0), (2.0, 10.0), (4.0, 20.0), (f64::NAN, 99.0), (3.0, f64::NAN)];
        let b = binned_means(&pts, 2);
        assert_eq!(b, vec![(1.0, 2.0), (3.0, 15.0)]);
        // an empty middle bin is skipped
        let b = binned_means(&[(0.0, 1.0), (3.0, 2.0)], 3);
        assert_eq!(b, vec![(0.5, 1.0), (2.5, 2.0)]);
        assert_eq!(binned_means(&[(5.0, 1.0), (5.0, 3.0)], 4), vec![(5.0, 2.0)]);
        assert!(binned_means(&[], 3).is_empty());
    }
}
