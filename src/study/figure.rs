//! The layout of a finished study's figure (`figures/study.rs` draws it): one panel a measure,
//! one line a value of the second axis, a fit's target and value on its measure's panel.

use super::{FitOutcome, Scale, Study, StudyKind, Table};
use crate::figures::{StudyLayout, StudyPanel, StudySeries, short};
use crate::math::Brief;

/// The layout of a finished study's figure.
pub fn figure_layout(study: &Study, table: &Table, fit: Option<&FitOutcome>) -> StudyLayout {
    let second = table.fields.get(1);
    let mut keys: Vec<f64> = Vec::new();
    if second.is_some() {
        for r in &table.rows {
            if !keys.contains(&r.values[1]) {
                keys.push(r.values[1]);
            }
        }
    } else {
        keys.push(f64::NAN);
    }
    let panels = table
        .measures
        .iter()
        .enumerate()
        .map(|(m, name)| {
            let series = keys
                .iter()
                .map(|&k| StudySeries {
                    label: second.map_or(name.clone(), |f| format!("{f} = {}", Brief(k))),
                    points: table
                        .rows
                        .iter()
                        .filter(|r| second.is_none() || r.values[1] == k)
                        .filter_map(|r| Some((r.values[0], r.means[m]?, r.stds[m].unwrap_or(0.0))))
                        .collect(),
                })
                .collect();
            let on_fit = fit.filter(|f| f.measure == name);
            StudyPanel {
                measure: name.clone(),
                series,
                target: on_fit.map(|f| f.target),
                value: on_fit.and_then(|f| f.value),
            }
        })
        .collect();
    let seeds = study.seeds;
    let title = match (&study.kind, fit) {
        (StudyKind::Fit(_), Some(f)) => match (f.value, f.achieved_mean) {
            (Some(v), Some(m)) => format!(
                "Fit: {} = {} gives {} = {} (target {}{})",
                f.field,
                short(v),
                f.measure,
                short(m),
                short(f.target),
                if f.reached { "" } else { ", not reached" }
            ),
            _ => format!(
                "Fit of {}: target {} = {} outside the range{}",
                f.field,
                f.measure,
                short(f.target),
                f.span.map_or(String::new(), |[l, h]| format!(
                    " (means {} to {})",
                    short(l),
                    short(h)
                ))
            ),
        },
        _ => format!("Study: {} points over {}", table.rows.len(), table.fields.join(" x ")),
    };
    StudyLayout {
        title,
        subtitle: format!(
            "{seeds} seed{} a point (base seed {}), mean +- sample std",
            if seeds == 1 { "" } else { "s" },
            study.base_seed
        ),
        x_desc: table.fields.first().cloned().unwrap_or_default(),
        log_x: study.scale() == Scale::Log,
        panels,
    }
}
