//! The figures: every one draws for a deposited bed, an empty bed and a one-sphere bed; the
//! SVG is well-formed XML with the expected elements; the PNG decodes to the stated size
//! and is not blank; the section of a hand-made bed has discs of the expected radii at the
//! expected places; the view hides what is behind; `powderbed figures` and `export` on a
//! run directory write what `powderbed run --figures --format` wrote.

use powderbed::analysis::{Analysis, analyse};
use powderbed::figures::{self, Figure, Input, Options, ViewColor};
use powderbed::jobspec::{AnalysisParams, JobSpec};
use powderbed::math::Vec3;
use powderbed::packing::{Boundary, NO_SUPPORT, Packing, RestKind, Sphere};
use std::process::Command;

fn sphere(x: f64, y: f64, z: f64, r: f64) -> Sphere {
    Sphere {
        center: Vec3::new(x, y, z),
        radius: r,
        rest: RestKind::Floor,
        supports: [NO_SUPPORT; 3],
        contacts: 0,
    }
}

fn job() -> JobSpec {
    crate::support::spec(
        r#"{"psd":{"kind":"lognormal","median_um":10,"sigma":0.3,"min_um":5,"max_um":20},
            "box":{"x_um":120,"y_um":100},"particles":800,"seed":3,"analysis":{"segment_um":30}}"#,
    )
}

/// Checks one drawn figure: well-formed SVG of the canvas width, a title naming the job,
/// a PNG of the stated size that is not blank.
fn check_image(what: &str, img: &figures::Image, expect: &[&str]) {
    let doc = roxmltree::Document::parse(&img.svg).unwrap_or_else(|e| panic!("{what}: {e}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg", "{what}");
    let width: u32 = root.attribute("width").unwrap().parse().unwrap();
    let height: u32 = root.attribute("height").unwrap().parse().unwrap();
    assert!(width >= 1600, "{what}: {width} px wide");
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").to_string())
        .collect();
    assert!(
        texts.iter().any(|t| t.contains("box") && t.contains("particles")),
        "{what}: no job line"
    );
    for e in expect {
        let found = texts.iter().any(|t| t.contains(e))
            || doc.descendants().any(|n| n.tag_name().name() == *e);
        assert!(found, "{what}: no {e}");
    }
    let png = resvg::tiny_skia::Pixmap::decode_png(&img.png).expect("PNG decodes");
    assert_eq!((png.width(), png.height()), (width, height), "{what}");
    let px = png.pixels();
    let dark = px.iter().filter(|p| p.red() < 128 && p.green() < 128 && p.blue() < 128).count();
    let colours: std::collections::HashSet<_> =
        px.iter().step_by(7).map(|p| (p.red(), p.green(), p.blue())).collect();
    // Text alone darkens a few thousand pixels; a blank canvas has one colour.
    assert!(
        dark > 2000 && colours.len() > 20,
        "{what}: blank? {dark} dark, {} colours",
        colours.len()
    );
}

#[test]
fn every_figure_draws_as_svg_and_png_with_axes_units_and_the_job() {
    let spec = job();
    let out = crate::support::run(&spec, 3);
    let input =
        Input { packing: &out.packing, analysis: &out.analysis, job: Some(&spec), layers: None };
    for fig in Figure::of_bed(false) {
        let img = figures::render(fig, &input, &Options::default()).unwrap();
        let expect: &[&str] = match fig {
            Figure::Psd => &["diameter (um)", "requested", "drawn diameters", "volume basis"],
            Figure::View => &["x (um)", "y (um)", "z (um)", "diameter (um)", "image"],
            Figure::Section => &["x (um)", "z (um)", "circle", "Section y = 50 um"],
            Figure::PorosityX => &["x (um)", "porosity", "exact profile", "mean of all cubes"],
            Figure::PorosityZ => {
                &["z (um)", "mean surface height H", "porosity of z bins", "H +- s_H"]
            }
            Figure::Surface => &["x (um)", "y (um)", "roughness", "surface height (um)", "image"],
            Figure::Segments => &["layer 0", "cube porosity", "x (um)"],
            Figure::Layers => unreachable!("a poured bed has no layers figure"),
        };
        check_image(fig.name(), &img, expect);
        // Deterministic: the same bytes again.
        let again = figures::render(fig, &input, &Options::default()).unwrap();
        assert!(again.svg == img.svg && again.png == img.png, "{}", fig.name());
    }
    // The other colourings and angles draw too.
    for color in ViewColor::ALL {
        let opts = Options { color, azimuth_deg: 120.0, elevation_deg: 90.0, ..Options::default() };
        let img = figures::render(Figure::View, &input, &opts).unwrap();
        check_image("view", &img, &["x (um)"]);
        if color == ViewColor::Rest {
            assert!(img.svg.contains("rest: floor"));
        }
    }
}

#[test]
fn empty_and_one_sphere_beds_draw_every_figure() {
    for (what, spheres, boundary) in [
        ("empty", vec![], Boundary::Periodic),
        ("one sphere", vec![sphere(5.0, 5.0, 2.0, 2.0)], Boundary::Walls),
    ] {
        let p = Packing::new(20.0, 10.0, boundary, spheres);
        let a = analyse(&p, &AnalysisParams::default());
        let input = Input { packing: &p, analysis: &a, job: None, layers: None };
        for fig in Figure::of_bed(false) {
            let img = figures::render(fig, &input, &Options::default())
                .unwrap_or_else(|e| panic!("{what} {}: {e}", fig.name()));
            roxmltree::Document::parse(&img.svg).unwrap();
            let png = resvg::tiny_skia::Pixmap::decode_png(&img.png).unwrap();
            assert!(png.width() >= 1600, "{what} {}", fig.name());
        }
    }
}

/// A hand-made periodic bed: the plane y = 5 cuts spheres 0 (dy = 0), 1 (dy = 1) and 3
/// (dy = -4, and it crosses x = Lx) and misses sphere 2 (dy = 3 > r).
fn hand_made() -> (Packing, Analysis) {
    let p = Packing::new(
        30.0,
        10.0,
        Boundary::Periodic,
        vec![
            sphere(10.0, 5.0, 2.0, 2.0), // cut through its centre: disc r = 2
            sphere(20.0, 6.0, 3.0, 1.5), // dy = 1: r = sqrt(1.25)
            sphere(15.0, 8.0, 1.0, 1.0), // dy = 3 > r: not cut
            sphere(29.5, 1.0, 6.0, 4.5), // dy = -4 (inside the box): r = sqrt(4.25); crosses x = Lx
        ],
    );
    let a = analyse(&p, &AnalysisParams::default());
    (p, a)
}

#[test]
fn section_of_a_hand_made_bed_has_the_expected_discs() {
    let (p, a) = hand_made();
    let input = Input { packing: &p, analysis: &a, job: None, layers: None };
    let l = figures::section_layout(&input, &Options::default(), "");
    assert_eq!(l.y_um, 5.0, "default plane Ly / 2");
    let by_id = |id: usize| l.discs.iter().filter(|d| d.id == id).copied().collect::<Vec<_>>();
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    let d0 = by_id(0);
    assert_eq!(d0.len(), 1);
    assert!(close(d0[0].x_um, 10.0) && close(d0[0].z_um, 2.0) && close(d0[0].r_um, 2.0));
    let d1 = by_id(1);
    assert!(d1.len() == 1 && close(d1[0].r_um, 1.25f64.sqrt()) && close(d1[0].x_um, 20.0));
    assert!(by_id(2).is_empty(), "a sphere the plane misses leaves no disc");
    // Sphere 3 crosses x = Lx: the disc and its periodic image at x - Lx.
    let d3 = by_id(3);
    assert_eq!(d3.len(), 2);
    assert!(d3.iter().all(|d| close(d.r_um, 4.25f64.sqrt()) && close(d.z_um, 6.0)));
    assert!(close(d3[0].x_um, 29.5) && close(d3[1].x_um, -0.5));

    // Another plane: y = 9.5 cuts sphere 3 (centre y = 1) through the periodic edge in y.
    let opts = Options { section_y_um: Some(9.5), ..Options::default() };
    let l = figures::section_layout(&input, &opts, "");
    let d3: Vec<_> = l.discs.iter().filter(|d| d.id == 3).collect();
    // Its centre y = 1 is 1.5 from 9.5 through the edge.
    assert!(!d3.is_empty() && close(d3[0].r_um, (4.5f64 * 4.5 - 1.5 * 1.5).sqrt()));

    // The SVG draws each disc as one circle, radii in proportion to the layout's.
    let img = figures::render(Figure::Section, &input, &Options::default()).unwrap();
    let doc = roxmltree::Document::parse(&img.svg).unwrap();
    let circles: Vec<(f64, f64, f64)> = doc
        .descendants()
        .filter(|n| {
            n.has_tag_name("circle")
                && n.parent().is_some_and(|g| g.attribute("clip-path").is_some())
        })
        .map(|n| {
            let f = |k: &str| n.attribute(k).unwrap().parse::<f64>().unwrap();
            (f("cx"), f("cy"), f("r"))
        })
        .collect();
    let l = figures::section_layout(&input, &Options::default(), "");
    assert_eq!(circles.len(), l.discs.len());
    let scale = circles[0].2 / l.discs[0].r_um;
    for (c, d) in circles.iter().zip(&l.discs) {
        assert!((c.2 - d.r_um * scale).abs() < 0.01, "radius {c:?} vs {d:?}");
        // Same scale along x and z (an equal-aspect section), z upwards.
        let dx = (c.0 - circles[0].0) - (d.x_um - l.discs[0].x_um) * scale;
        let dz = (c.1 - circles[0].1) + (d.z_um - l.discs[0].z_um) * scale;
        assert!(dx.abs() < 0.02 && dz.abs() < 0.02, "{c:?} vs {d:?}");
    }
}

#[test]
fn psd_layout_compares_the_requested_distribution_with_the_drawn_one() {
    let spec = job();
    let out = crate::support::run(&spec, 3);
    let input =
        Input { packing: &out.packing, analysis: &out.analysis, job: Some(&spec), layers: None };
    let l = figures::psd_layout(&input, "");
    assert_eq!(l.edges.len(), figures::PSD_BINS + 1);
    for panel in &l.panels {
        // Each is a density: its integral over the bins is 1.
        let integral = |v: &[f64]| -> f64 {
            v.iter().enumerate().map(|(k, x)| x * (l.edges[k + 1] - l.edges[k])).sum()
        };
        assert!((integral(&panel.drawn) - 1.0).abs() < 1e-9, "{}", panel.basis);
        let req = panel.requested.as_ref().unwrap();
        assert!((integral(req) - 1.0).abs() < 1e-6, "{}", panel.basis);
        // 800 draws follow the request within a few percent of the mass.
        let diff: f64 = panel
            .drawn
            .iter()
            .zip(req)
            .enumerate()
            .map(|(k, (a, b))| (a - b).abs() * (l.edges[k + 1] - l.edges[k]))
            .sum();
        assert!(diff < 0.35, "{}: {diff}", panel.basis);
    }
    // Without the job there is no requested curve.
    let bare = Input { job: None, ..input };
    assert!(figures::psd_layout(&bare, "").panels[0].requested.is_none());
}

#[test]
fn option_file_names_and_the_memory_bound() {
    let d = Options::default();
    assert_eq!(d.file_stem(Figure::View), "view");
    assert_eq!(d.file_stem(Figure::Psd), "psd");
    let o = Options { color: ViewColor::Rest, azimuth_deg: 45.0, section_y_um: Some(2.5), ..d };
    assert_eq!(o.file_stem(Figure::View), "view-color=rest-azimuth=45");
    assert_eq!(o.file_stem(Figure::Section), "section-y=2.5");
    assert_eq!(o.file_stem(Figure::Psd), "psd");
    // Found by schemathesis: a tiny elevation written as a plain decimal was a file name of
    // 230 bytes (past what a file system takes); long numbers go in scientific notation.
    let tiny = Options { elevation_deg: 1.3351174529655101e-216, azimuth_deg: -1.5e300, ..d };
    assert_eq!(
        tiny.file_stem(Figure::View),
        "view-azimuth=-1.5e300-elevation=1.3351174529655101e-216"
    );
    let (p, _) = hand_made();
    assert!(Options { elevation_deg: 91.0, ..d }.validate(p.ly).is_err());
    assert!(Options { section_y_um: Some(11.0), ..d }.validate(p.ly).is_err());
    assert!(o.validate(p.ly).is_ok());
    // The bound grows with the bed and covers at least the z-buffer of the largest raster.
    let bed = |spheres: u64| powderbed::packing::BedGeometry {
        lx: 1000.0,
        ly: 1000.0,
        d_min: 10.0,
        d_max: 10.0,
        boundary: powderbed::packing::Boundary::Periodic,
        spheres,
        height_um: 100.0,
    };
    assert!(figures::peak_bytes(&bed(1_000_000)) > figures::peak_bytes(&bed(1000)));
    let zbuf = 4 * u64::from(figures::WIDTH) * 1200 * 9;
    assert!(figures::peak_bytes(&bed(0)) > zbuf);
}

fn powderbed() -> Command {
    Command::new(env!("CARGO_BIN_EXE_powderbed"))
}

#[test]
fn figures_and_export_of_a_run_directory_equal_what_run_wrote() {
    let tmp = tempfile::tempdir().unwrap();
    let job = tmp.path().join("job.json");
    std::fs::write(
        &job,
        r#"{"psd":{"kind":"uniform","min_um":8,"max_um":12},"box":{"x_um":80,"y_um":80},
            "particles":300,"boundary":"walls"}"#,
    )
    .unwrap();
    let out = tmp.path().join("out");
    let st = powderbed()
        .arg("run")
        .arg(&job)
        .arg("--out")
        .arg(&out)
        .args(["--format", "vtp,lammps,xyz", "--figures"])
        .status()
        .unwrap();
    assert!(st.success());
    let read = |p: &std::path::Path| std::fs::read(p).unwrap();
    let first: Vec<(String, Vec<u8>)> = Figure::of_bed(false)
        .iter()
        .flat_map(|f| ["svg", "png"].map(|e| format!("figures/{}.{e}", f.name())))
        .chain(["packing.vtp", "packing.dump", "packing.xyz"].map(String::from))
        .map(|n| {
            let bytes = read(&out.join(&n));
            (n, bytes)
        })
        .collect();
    // The seed the job drew is recorded in job.json.
    let recorded: serde_json::Value = serde_json::from_slice(&read(&out.join("job.json"))).unwrap();
    assert!(recorded["seed"].is_u64());
    for (n, _) in &first {
        std::fs::remove_file(out.join(n)).unwrap();
    }
    assert!(powderbed().arg("figures").arg(&out).status().unwrap().success());
    assert!(
        powderbed()
            .arg("export")
            .arg(&out)
            .args(["--format", "vtp,lammps,xyz"])
            .status()
            .unwrap()
            .success()
    );
    for (n, bytes) in &first {
        assert!(read(&out.join(n)) == *bytes, "{n} differs from what run wrote");
    }
    // Options go into the file name; only the named figures are drawn.
    let st = powderbed()
        .arg("figures")
        .arg(&out)
        .args([
            "--only",
            "view,section",
            "--color",
            "rest",
            "--azimuth",
            "-20",
            "--section-y",
            "10",
        ])
        .status()
        .unwrap();
    assert!(st.success());
    assert!(out.join("figures/view-color=rest-azimuth=-20.png").is_file());
    assert!(out.join("figures/section-y=10.svg").is_file());
    // Bad names and values: exit status 2, the allowed values on stderr.
    let o = powderbed().arg("figures").arg(&out).args(["--only", "pie"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("psd, view, section"));
    let o = powderbed().arg("export").arg(&out).args(["--format", "pdb"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("vtp, lammps, xyz"));
    let o = powderbed().arg("figures").arg(tmp.path()).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "a directory without results");
    assert!(!tmp.path().join("figures").exists(), "nothing written into a non-run directory");
}
