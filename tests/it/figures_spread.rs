//! The figures of spread runs: the `layers` figure's points and limit for a 3-layer run, the
//! section's substrate and blade lines at their heights (melted and not), the struck
//! layer's surface, and `powderbed figures` on spread and poured run directories (a poured
//! run has no `layers`, and asking for it is exit status 2).

use powderbed::figures::{self, Figure, Input, Options};
use powderbed::job::JobOutput;
use powderbed::jobspec::JobSpec;
use std::process::Command;

/// A small spread job: 3 layers of 20 um of 8-12 um spheres on 60 x 60 um.
fn spread_job(melt: bool) -> JobSpec {
    crate::support::spec(&format!(
        r#"{{"psd":{{"kind":"uniform","min_um":8,"max_um":12}},"box":{{"x_um":60,"y_um":60}},
            "seed":5,"spread":{{"layer_um":20,"layers":3,"melt":{melt}}}}}"#
    ))
}

fn input<'a>(spec: &'a JobSpec, out: &'a JobOutput) -> Input<'a> {
    Input {
        packing: &out.packing,
        analysis: &out.analysis,
        job: Some(spec),
        layers: out.layers.as_deref(),
    }
}

/// Well-formed SVG whose text holds each of `expect`, and a PNG of its size.
fn check_svg_png(what: &str, img: &figures::Image, expect: &[&str]) -> Vec<String> {
    let doc = roxmltree::Document::parse(&img.svg).unwrap_or_else(|e| panic!("{what}: {e}"));
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").to_string())
        .collect();
    for e in expect {
        assert!(texts.iter().any(|t| t.contains(e)), "{what}: no text {e:?} in {texts:?}");
    }
    let root = doc.root_element();
    let w: u32 = root.attribute("width").unwrap().parse().unwrap();
    let h: u32 = root.attribute("height").unwrap().parse().unwrap();
    let png = resvg::tiny_skia::Pixmap::decode_png(&img.png).expect("PNG decodes");
    assert_eq!((png.width(), png.height()), (w, h), "{what}");
    texts
}

#[test]
fn layers_figure_has_a_point_a_layer_and_the_limit_at_gap_limit_over_t() {
    let spec = spread_job(true);
    let out = crate::support::run(&spec, 5);
    let rows = out.layers.as_deref().expect("a spread run has layers");
    assert_eq!(rows.len(), 3);
    let l = figures::layers_layout(&input(&spec, &out), rows, "");
    assert_eq!(l.layer_um, 20.0);
    assert_eq!(l.phi.len(), 3);
    assert_eq!(l.gap.len(), 3);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(l.phi[k], (f64::from(r.layer), r.phi));
        assert_eq!(l.gap[k], (f64::from(r.layer), r.gap_um / 20.0));
    }
    // The first gap is t; later ones deeper (the melted layer shrank).
    assert_eq!(l.gap[0].1, 1.0);
    assert!(l.gap[1].1 > 1.0 && l.gap[2].1 > l.gap[1].1, "{:?}", l.gap);
    let spread = out.summary.spread.as_ref().unwrap();
    let limit = spread.gap_limit_um.unwrap() / 20.0;
    assert!((l.limit.unwrap() - limit).abs() < 1e-12, "{:?} vs {limit}", l.limit);
    // rho_s = 1: the limit is 1 / phi_last, phi_last the mean of the three layers.
    let phi_last = rows.iter().map(|r| r.phi).sum::<f64>() / 3.0;
    assert!((limit - 1.0 / phi_last).abs() < 1e-12);

    let img = figures::render(Figure::Layers, &input(&spec, &out), &Options::default()).unwrap();
    check_svg_png(
        "layers",
        &img,
        &["layer n", "phi_n = s_n / h_n", "h_n / t", "limit rho_s / phi_last", "box"],
    );
    let again = figures::render(Figure::Layers, &input(&spec, &out), &Options::default()).unwrap();
    assert!(again.svg == img.svg && again.png == img.png, "deterministic");

    // Without melting the gap is t after the first layer: no limit is drawn.
    let spec = spread_job(false);
    let out = crate::support::run(&spec, 5);
    let l = figures::layers_layout(&input(&spec, &out), out.layers.as_deref().unwrap(), "");
    assert!(l.limit.is_none());
    assert!(l.gap.iter().all(|g| g.1 == 1.0), "{:?}", l.gap);

    // A poured bed has no layers figure.
    let poured = Input { layers: None, ..input(&spec, &out) };
    let e = figures::render(Figure::Layers, &poured, &Options::default()).err().unwrap();
    assert!(e.to_string().contains("spread runs only"), "{e}");
}

/// A plot's rectangle in the SVG: x, y, width, height (pixels).
type Rect = (f64, f64, f64, f64);

/// The `(y, label)` of each level line in a section's SVG, and the plot's rectangle.
fn level_lines(svg: &str) -> (Vec<(f64, String)>, Rect) {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let f = |n: roxmltree::Node, k: &str| n.attribute(k).unwrap().parse::<f64>().unwrap();
    let clip = doc.descendants().find(|n| n.has_tag_name("clipPath")).unwrap();
    let r = clip.children().find(|n| n.has_tag_name("rect")).unwrap();
    let rect = (f(r, "x"), f(r, "y"), f(r, "width"), f(r, "height"));
    let lines = doc
        .descendants()
        .filter(|n| n.has_tag_name("line") && n.attribute("class") == Some("level"))
        .map(|n| {
            assert_eq!(f(n, "y1"), f(n, "y2"), "horizontal");
            let label = n.next_sibling_element().and_then(|t| t.text()).unwrap_or("").to_string();
            (f(n, "y1"), label)
        })
        .collect();
    (lines, rect)
}

#[test]
fn section_of_a_spread_bed_draws_the_substrate_and_blades_at_their_heights() {
    for melt in [true, false] {
        let spec = spread_job(melt);
        let out = crate::support::run(&spec, 5);
        let rows = out.layers.as_deref().unwrap();
        let l = figures::section_layout(&input(&spec, &out), &Options::default(), "");
        let z: Vec<f64> = l.levels.iter().map(|v| v.z_um).collect();
        let want: Vec<f64> = if melt {
            // The last layer alone, on its substrate: its blade a gap above.
            let last = &rows[2];
            assert!((out.packing.substrate_um - last.substrate_um).abs() < 1e-12);
            assert!(last.substrate_um > 0.0);
            vec![0.0, last.blade_um - last.substrate_um]
        } else {
            // Every layer's blade, g1 + (n - 1) t above the floor.
            vec![0.0, 20.0, 40.0, 60.0]
        };
        assert_eq!(z.len(), want.len(), "melt {melt}: {z:?}");
        for (a, b) in z.iter().zip(&want) {
            assert!((a - b).abs() < 1e-9, "melt {melt}: {z:?} vs {want:?}");
        }
        assert!(l.levels[0].label.starts_with(if melt { "substrate" } else { "floor" }));
        assert_eq!(l.levels.last().unwrap().label, "blade, layer 3");
        assert!(l.top_um >= *want.last().unwrap(), "the plot reaches the highest blade");

        // In the SVG each line lies at its height on the plot's equal scale.
        let img =
            figures::render(Figure::Section, &input(&spec, &out), &Options::default()).unwrap();
        check_svg_png("section", &img, &["blade, layer 3", "x (um)"]);
        let (lines, (_, y, w, h)) = level_lines(&img.svg);
        assert_eq!(lines.len(), want.len());
        let scale = w / l.lx_um;
        for ((py, label), (z, lv)) in lines.iter().zip(want.iter().zip(&l.levels)) {
            assert!((py - (y + h - z * scale)).abs() < 0.01, "{label}: {py} for z {z}");
            assert_eq!(*label, lv.label);
        }

        // The surface is the struck layer's.
        let img =
            figures::render(Figure::Surface, &input(&spec, &out), &Options::default()).unwrap();
        check_svg_png("surface", &img, &["Struck layer 3 from above"]);
    }
}

fn powderbed() -> Command {
    Command::new(env!("CARGO_BIN_EXE_powderbed"))
}

/// `powderbed run JOB --out DIR` of `job` (JSON text) in `tmp`; returns DIR.
fn run_dir(tmp: &std::path::Path, name: &str, job: &str) -> std::path::PathBuf {
    let file = tmp.join(format!("{name}.json"));
    std::fs::write(&file, job).unwrap();
    let out = tmp.join(name);
    let st = powderbed().arg("run").arg(&file).arg("--out").arg(&out).status().unwrap();
    assert!(st.success(), "powderbed run {name}");
    out
}

#[test]
fn figures_of_a_spread_run_directory_include_layers_and_a_poured_one_refuses_them() {
    let tmp = tempfile::tempdir().unwrap();
    let spread = run_dir(
        tmp.path(),
        "spread",
        r#"{"psd":{"kind":"uniform","min_um":8,"max_um":12},"box":{"x_um":60,"y_um":60},
            "seed":2,"spread":{"layer_um":20,"layers":2}}"#,
    );
    // The run directory reads back with its layers.
    let back = powderbed::export::read_run_dir(&spread).unwrap();
    let rows = back.layers.as_ref().expect("layers.json read back");
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1].layer, 2);

    assert!(powderbed().arg("figures").arg(&spread).status().unwrap().success());
    for f in Figure::ALL {
        for ext in ["svg", "png"] {
            let p = spread.join(format!("figures/{}.{ext}", f.name()));
            assert!(p.is_file(), "{}", p.display());
        }
    }
    let svg = std::fs::read_to_string(spread.join("figures/layers.svg")).unwrap();
    roxmltree::Document::parse(&svg).unwrap();
    assert!(svg.contains("Spread layers: 2 of t = 20 um"));
    // Drawn by `figures` as by the library from the same directory.
    let analysis =
        powderbed::analysis::analyse(&back.packing, &back.job.as_ref().unwrap().analysis);
    let input = Input {
        packing: &back.packing,
        analysis: &analysis,
        job: back.job.as_ref(),
        layers: back.layers.as_deref(),
    };
    assert_eq!(figures::render_svg(Figure::Layers, &input, &Options::default()).unwrap(), svg);

    let poured = run_dir(
        tmp.path(),
        "poured",
        r#"{"psd":{"kind":"uniform","min_um":8,"max_um":12},"box":{"x_um":60,"y_um":60},
            "particles":60,"seed":2}"#,
    );
    assert!(powderbed::export::read_run_dir(&poured).unwrap().layers.is_none());
    assert!(powderbed().arg("figures").arg(&poured).status().unwrap().success());
    assert!(poured.join("figures/section.svg").is_file());
    assert!(!poured.join("figures/layers.svg").exists(), "a poured run has no layers figure");
    let o = powderbed().arg("figures").arg(&poured).args(["--only", "layers"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("`layers` is drawn for spread runs only"), "{err}");
    assert!(err.contains("psd, view, section"), "{err}");
    assert!(!poured.join("figures/layers.png").exists());
}
