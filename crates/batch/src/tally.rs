//! The summary of a batch, added up one line at a time.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::line::{Line, Status};

/// The slowest missions a summary names.
pub const SLOWEST: usize = 5;

/// What a batch's summary says, added up one line at a time: it does not grow with the batch
/// (a batch of 10^6 missions holds no line once it is written).
#[derive(Debug, Default)]
pub struct Tally {
    /// Lines by status.
    statuses: BTreeMap<Status, usize>,
    /// 25 m distance bands: (band start, feasible, total).
    bands: BTreeMap<u64, (usize, usize)>,
    /// Missions by hop count.
    hops: BTreeMap<usize, usize>,
    /// The slowest, slowest first (ties by id): (time, id, status).
    slowest: Vec<(f64, String, Status)>,
}

impl Tally {
    /// Adds one line.
    pub fn add(&mut self, l: &Line) {
        *self.statuses.entry(l.status).or_default() += 1;
        let band = self.bands.entry((l.distance_m() / 25.0).floor() as u64 * 25).or_default();
        band.1 += 1;
        if l.status == Status::Feasible {
            band.0 += 1;
        }
        if let Some(n) = l.hop_count {
            *self.hops.entry(n).or_default() += 1;
        }
        self.slowest.push((l.time_s, l.id.clone(), l.status));
        self.keep_slowest();
    }

    /// Both tallies in one; the same whatever the order they were added in.
    #[must_use]
    pub fn merged(mut self, other: Self) -> Self {
        for (status, n) in other.statuses {
            *self.statuses.entry(status).or_default() += n;
        }
        for (band, (ok, n)) in other.bands {
            let b = self.bands.entry(band).or_default();
            (b.0, b.1) = (b.0 + ok, b.1 + n);
        }
        for (h, n) in other.hops {
            *self.hops.entry(h).or_default() += n;
        }
        self.slowest.extend(other.slowest);
        self.keep_slowest();
        self
    }

    fn keep_slowest(&mut self) {
        self.slowest.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        self.slowest.truncate(SLOWEST);
    }

    /// The 25 m bands of start-goal distance, nearest first: (band start in m, feasible
    /// missions, missions).
    pub fn bands(&self) -> impl Iterator<Item = (u64, usize, usize)> + '_ {
        self.bands.iter().map(|(&from, &(ok, n))| (from, ok, n))
    }

    /// (hop count, feasible missions with that many hops), fewest first.
    pub fn hops(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.hops.iter().map(|(&h, &n)| (h, n))
    }

    /// The slowest missions, slowest first: (time in s, id, status).
    #[must_use]
    pub fn slowest(&self) -> &[(f64, String, Status)] {
        &self.slowest
    }

    /// How many lines in all.
    #[must_use]
    pub fn missions(&self) -> usize {
        self.statuses.values().sum()
    }

    /// How many lines have `status`.
    #[must_use]
    pub fn count(&self, status: Status) -> usize {
        self.statuses.get(&status).copied().unwrap_or(0)
    }
}

/// The summary `saltus batch` and `saltus merge` print: missions by status, feasibility by
/// distance band, hop counts, the slowest missions.
#[must_use]
pub fn summary(t: &Tally) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} missions: {} feasible, {} infeasible, {} errors",
        t.missions(),
        t.count(Status::Feasible),
        t.count(Status::Infeasible),
        t.count(Status::Error)
    );
    let _ = writeln!(out, "feasibility by distance:");
    for (band, (ok, n)) in &t.bands {
        let _ = writeln!(
            out,
            "  {band:>5}-{:<5} m  {:>5.1} % of {n}",
            band + 25,
            100.0 * *ok as f64 / *n as f64
        );
    }
    let _ = writeln!(out, "hops:");
    for (h, n) in &t.hops {
        let _ = writeln!(out, "  {h:>3} hops  {n}");
    }
    let _ = writeln!(out, "slowest:");
    for (time_s, id, status) in &t.slowest {
        let _ = writeln!(out, "  {id} {time_s:.3} s ({})", status.name());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(id: &str, distance_m: f64, status: Status, hops: Option<usize>, time_s: f64) -> Line {
        Line { status, hop_count: hops, time_s, ..Line::fresh(id, [distance_m, 0.0, 0.0]) }
    }

    #[test]
    fn a_tally_is_the_same_whatever_the_order_and_keeps_only_the_slowest() {
        let lines: Vec<Line> = (0..40)
            .map(|i| {
                let feasible = i % 3 != 0;
                line(
                    &format!("m-{i}"),
                    f64::from(i) * 4.0,
                    if feasible { Status::Feasible } else { Status::Infeasible },
                    feasible.then_some(1 + i as usize % 4),
                    // Ties in time: the ids decide.
                    f64::from(i % 7),
                )
            })
            .collect();
        let mut one = Tally::default();
        for l in &lines {
            one.add(l);
        }
        // In two parts added in the other order, as the threads of a batch do.
        let (mut a, mut b) = (Tally::default(), Tally::default());
        for l in lines.iter().rev() {
            if l.id.len() % 2 == 0 { &mut a } else { &mut b }.add(l);
        }
        let two = b.merged(a);
        assert_eq!(summary(&one), summary(&two));
        assert_eq!(one.bands().collect::<Vec<_>>(), two.bands().collect::<Vec<_>>());
        assert_eq!(one.hops().collect::<Vec<_>>(), two.hops().collect::<Vec<_>>());
        assert_eq!(one.slowest.len(), SLOWEST);
        let slow: Vec<&str> = one.slowest.iter().map(|s| s.1.as_str()).collect();
        assert_eq!(slow, ["m-13", "m-20", "m-27", "m-34", "m-6"]);
        let text = summary(&one);
        assert!(text.starts_with("40 missions: 26 feasible, 14 infeasible, 0 errors"), "{text}");
        // 0-25 m: i = 0..=6, of which 0, 3 and 6 infeasible.
        assert!(text.contains("    0-25    m   57.1 % of 7"), "{text}");
    }
}
