//! `sweep.md`: per terrain × duration, each variant's largest and weakest
//! survivable impulse, which variant wins in each direction and by how much.

use super::plot::{groups, stem, Group};
use super::table::{Meta, Row};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One variant's figures in one group.
struct VariantStats<'a> {
    name: &'a str,
    best: &'a Row,
    weakest: &'a Row,
    mean: f64,
    wins: usize,
    limit: String,
}

/// The text of `sweep.md`.
pub fn markdown(rows: &[Row], meta: &Meta) -> String {
    let mut md = String::new();
    let name = meta.spec.get("name").and_then(|v| v.as_str()).unwrap_or("sweep");
    let _ = writeln!(md, "# Push-recovery envelope: {name}\n");
    let runs: u64 = rows.iter().map(|r| u64::from(r.runs)).sum();
    let _ = writeln!(
        md,
        "{} bisections ({} of {} jobs), {runs} simulations.\n",
        rows.len(),
        rows.len(),
        meta.jobs_total
    );
    let _ = writeln!(md, "**Criterion**: {}.\n", meta.criterion);
    let _ = writeln!(
        md,
        "The push acts through the base origin, horizontally, at the angle given (0° = +x, 90° = +y); \
         the limit is the largest force survived, bisected to the spec's tolerance (assuming survival \
         is monotone in the force). Impulse = force × duration.\n"
    );
    let mut overall: BTreeMap<String, usize> = BTreeMap::new();
    for g in groups(rows) {
        let stats = group_stats(&g);
        section(&mut md, &g, &stats);
        if let Some(w) = winner(&stats) {
            *overall.entry(w.name.to_string()).or_default() += 1;
        }
    }
    if !overall.is_empty() {
        let _ =
            writeln!(md, "## Overall\n\nBest weakest-direction impulse, groups won (terrain × duration):\n");
        for (name, wins) in &overall {
            let _ = writeln!(md, "- {name}: {wins}");
        }
    }
    md
}

fn group_stats<'a>(g: &Group<'a>) -> Vec<VariantStats<'a>> {
    let directions = direction_winners(g);
    g.curves
        .iter()
        .filter_map(|(name, rows)| {
            let best = rows.iter().copied().max_by(|a, b| a.impulse.total_cmp(&b.impulse))?;
            let weakest = rows.iter().copied().min_by(|a, b| a.impulse.total_cmp(&b.impulse))?;
            let mean = rows.iter().map(|r| r.impulse).sum::<f64>() / rows.len() as f64;
            let wins = directions.iter().filter(|(_, w, _, _)| w == name).count();
            Some(VariantStats { name, best, weakest, mean, wins, limit: limiting(rows) })
        })
        .collect()
}

/// The most common failure above the limit, with its count.
fn limiting(rows: &[&Row]) -> String {
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for r in rows {
        *counts.entry(r.failed_first.map_or("none", |f| f.name())).or_default() += 1;
    }
    let top = counts.iter().max_by_key(|(_, &n)| n);
    top.map(|(name, n)| format!("{name} ({n}/{})", rows.len())).unwrap_or_default()
}

/// Per direction: (direction, best variant or `tie`, its impulse, margin over the runner-up in %).
fn direction_winners<'a>(g: &Group<'a>) -> Vec<(f64, &'a str, f64, Option<f64>)> {
    let mut by_dir: BTreeMap<i64, Vec<(&'a str, f64, f64)>> = BTreeMap::new();
    for (name, rows) in &g.curves {
        for r in rows {
            let key = (r.direction_deg * 1000.0).round() as i64;
            by_dir.entry(key).or_default().push((name, r.impulse, r.direction_deg));
        }
    }
    by_dir
        .into_values()
        .filter_map(|mut list| {
            list.sort_by(|a, b| b.1.total_cmp(&a.1));
            let (first, second) = (list.first()?, list.get(1));
            if second.is_some_and(|s| s.1 >= first.1) {
                return Some((first.2, "tie", first.1, None));
            }
            let margin = second.filter(|s| s.1 > 0.0).map(|s| 100.0 * (first.1 / s.1 - 1.0));
            Some((first.2, first.0, first.1, margin))
        })
        .collect()
}

/// Variants by largest weakest-direction impulse, then largest mean (listed order on a tie).
fn ranked<'a, 'b>(stats: &'b [VariantStats<'a>]) -> Vec<&'b VariantStats<'a>> {
    let mut list: Vec<_> = stats.iter().collect();
    list.sort_by(|a, b| b.weakest.impulse.total_cmp(&a.weakest.impulse).then(b.mean.total_cmp(&a.mean)));
    list
}

fn winner<'a, 'b>(stats: &'b [VariantStats<'a>]) -> Option<&'b VariantStats<'a>> {
    ranked(stats).first().copied()
}

fn section(md: &mut String, g: &Group<'_>, stats: &[VariantStats<'_>]) {
    let _ = writeln!(md, "## {}, push {} s\n", g.terrain, g.duration);
    let _ = writeln!(md, "![polar plot]({}.png)\n", stem(g));
    let _ = writeln!(
        md,
        "| variant | largest impulse (N·s) | at | weakest impulse (N·s) | at | mean (N·s) | directions won | failed first above the limit |"
    );
    let _ = writeln!(md, "|---|---:|---:|---:|---:|---:|---:|---|");
    for s in stats {
        let _ = writeln!(
            md,
            "| {} | {:.2} | {:.1}° | {:.2} | {:.1}° | {:.2} | {} | {} |",
            s.name,
            s.best.impulse,
            s.best.direction_deg,
            s.weakest.impulse,
            s.weakest.direction_deg,
            s.mean,
            s.wins,
            s.limit
        );
    }
    let order = ranked(stats);
    if let Some(w) = order.first() {
        let runner = order.get(1);
        let _ = write!(
            md,
            "\n**Winner** (largest weakest-direction impulse): {} at {:.2} N·s",
            w.name, w.weakest.impulse
        );
        match runner {
            Some(r) if r.weakest.impulse > 0.0 => {
                let pct = 100.0 * (w.weakest.impulse / r.weakest.impulse - 1.0);
                let _ = writeln!(md, ", {pct:+.1} % over {} ({:.2} N·s).\n", r.name, r.weakest.impulse);
            }
            Some(r) => {
                let _ = writeln!(md, "; {} survives no push in some direction.\n", r.name);
            }
            None => md.push_str(".\n\n"),
        }
    }
    direction_table(md, g);
}

fn direction_table(md: &mut String, g: &Group<'_>) {
    if g.curves.len() < 2 {
        return;
    }
    let _ = writeln!(md, "| direction | best variant | impulse (N·s) | over the runner-up |");
    let _ = writeln!(md, "|---:|---|---:|---:|");
    for (dir, name, impulse, margin) in direction_winners(g) {
        let margin = margin.map(|m| format!("{m:+.1} %")).unwrap_or_else(|| "—".into());
        let _ = writeln!(md, "| {dir:.1}° | {name} | {impulse:.2} | {margin} |");
    }
    md.push('\n');
}
