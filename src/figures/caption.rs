//! The line under every figure's title that names the job: its size distribution, box,
//! number of particles and porosity.

use super::Input;
use crate::packing::Boundary;
use serde_json::Value;

/// `PSD | box | particles | porosity` of the job behind `input`.
pub fn caption(input: &Input<'_>) -> String {
    let a = input.analysis;
    let psd = input.job.map_or_else(
        || format!("d {} to {} um", short(a.d_min_um), short(a.d_max_um)),
        |j| j.psd.stated().map_or_else(|| "size distribution".to_string(), describe_psd),
    );
    let boundary = match a.boundary {
        Boundary::Periodic => "periodic",
        Boundary::Walls => "walls",
    };
    let porosity = match (a.porosity_bulk, a.porosity_apparent) {
        (Some(b), _) => format!("bulk porosity {b:.3}"),
        (None, Some(p)) => format!("apparent porosity {p:.3}"),
        (None, None) => "no porosity (empty bed)".to_string(),
    };
    format!(
        "{psd}  |  box {} x {} um, {boundary}  |  {} particles  |  {porosity}",
        short(a.box_um.x),
        short(a.box_um.y),
        a.particles
    )
}

/// A number for a caption: at most 4 significant digits, no trailing zeros.
pub fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// `kind (param value, ..., basis)` of a stated `psd` object.
fn describe_psd(v: &Value) -> String {
    let Some(obj) = v.as_object() else { return "size distribution".into() };
    let kind = obj.get("kind").and_then(Value::as_str).unwrap_or("psd");
    let mut parts = Vec::new();
    for (k, val) in obj {
        match (k.as_str(), val) {
            ("kind" | "basis", _) => {}
            (_, Value::Number(n)) => {
                let name = k.strip_suffix("_um").unwrap_or(k);
                let unit = if k.ends_with("_um") { " um" } else { "" };
                parts.push(format!("{name} {}{unit}", short(n.as_f64().unwrap_or(f64::NAN))));
            }
            (_, Value::Array(a)) => parts.push(format!("{} {k}", a.len())),
            _ => {}
        }
    }
    if kind != "monodisperse" {
        let basis = obj.get("basis").and_then(Value::as_str).unwrap_or("volume");
        parts.push(format!("{basis} basis"));
    }
    format!("{kind} ({})", parts.join(", "))
}
