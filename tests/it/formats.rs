//! The viewer and simulation formats, read back by readers that share no code with the
//! writers: `vtkio` for VTK XML PolyData, and strict parsers of the LAMMPS dump and extended
//! XYZ grammars written here from the formats' documentation. Each is checked sphere by
//! sphere against the CSV, for a periodic and a walled bed, an empty bed and one sphere.

use powderbed::export::{
    ResultFile, read_packing_csv, write_lammps, write_packing_csv, write_vtp, write_xyz,
};
use powderbed::math::Vec3;
use powderbed::packing::{Boundary, NO_SUPPORT, Packing, RestKind, Sphere};
use vtkio::model::{Attribute, DataSet, Piece, VertexNumbers};

/// A small deposited bed.
fn deposited(boundary: &str, n: u64) -> Packing {
    let spec = crate::support::spec(&format!(
        r#"{{"psd":{{"kind":"uniform","min_um":6,"max_um":14}},"box":{{"x_um":80,"y_um":70}},
            "particles":{n},"boundary":"{boundary}","seed":5}}"#
    ));
    crate::support::run(&spec, 5).packing
}

fn one_sphere() -> Packing {
    let s = Sphere {
        center: Vec3::new(1.0 / 3.0, 2.5, 0.75),
        radius: 0.75,
        rest: RestKind::Floor,
        supports: [NO_SUPPORT; 3],
        contacts: 0,
    };
    Packing::new(10.0, 12.0, Boundary::Walls, vec![s])
}

fn empty() -> Packing {
    Packing::new(10.0, 10.0, Boundary::Periodic, vec![])
}

/// The beds every format is checked on.
fn beds() -> Vec<(&'static str, Packing)> {
    vec![
        ("periodic", deposited("periodic", 400)),
        ("walls", deposited("walls", 300)),
        ("one sphere", one_sphere()),
        ("empty", empty()),
    ]
}

/// The spheres as the CSV gives them: the reference every format is compared with.
fn via_csv(p: &Packing) -> Vec<Sphere> {
    let mut csv = Vec::new();
    write_packing_csv(p, &mut csv).unwrap();
    read_packing_csv(csv.as_slice()).ok().expect("the CSV reads back").0
}

fn top(p: &Packing) -> f64 {
    powderbed::export::bed_top_um(p)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-15 * a.abs().max(b.abs())
}

#[test]
fn vtp_reads_back_in_vtkio_sphere_by_sphere() {
    for (what, p) in beds() {
        let mut out = Vec::new();
        write_vtp(&p, &mut out).unwrap();
        let vtk = vtkio::Vtk::parse_xml(out.as_slice()).unwrap_or_else(|e| panic!("{what}: {e:?}"));
        let DataSet::PolyData { pieces, .. } = vtk.data else { panic!("{what}: not PolyData") };
        assert_eq!(pieces.len(), 1);
        let Piece::Inline(piece) = pieces.into_iter().next().unwrap() else { panic!() };
        let reference = via_csv(&p);
        let n = reference.len();
        let points: Vec<f64> = piece.points.clone().into_vec().expect("Float64 points");
        assert_eq!(points.len(), 3 * n, "{what}");
        match &piece.verts {
            Some(VertexNumbers::XML { connectivity, offsets }) => {
                assert_eq!(*connectivity, (0..n as u64).collect::<Vec<_>>());
                assert_eq!(*offsets, (1..=n as u64).collect::<Vec<_>>());
            }
            None if n == 0 => {}
            v => panic!("{what}: verts {v:?}"),
        }
        let array = |name: &str| -> vtkio::model::IOBuffer {
            piece
                .data
                .point
                .iter()
                .find_map(|a| match a {
                    Attribute::DataArray(d) if d.name == name => Some(d.data.clone()),
                    _ => None,
                })
                .unwrap_or_else(|| panic!("{what}: no point array {name}"))
        };
        let radius: Vec<f64> = array("radius").into_vec().unwrap();
        let diameter: Vec<f64> = array("diameter").into_vec().unwrap();
        let id: Vec<i64> = array("id").into_vec().unwrap();
        let rest: Vec<i32> = array("rest").into_vec().unwrap();
        let contacts: Vec<i32> = array("contacts").into_vec().unwrap();
        for (i, s) in reference.iter().enumerate() {
            // Binary Float64: the very bits.
            assert_eq!(points[3 * i..3 * i + 3], [s.center.x, s.center.y, s.center.z]);
            assert_eq!(radius[i], s.radius);
            assert_eq!(diameter[i], 2.0 * s.radius);
            assert_eq!(id[i], i as i64);
            assert_eq!(rest[i], s.rest as i32);
            assert_eq!(RestKind::ALL[rest[i] as usize], s.rest);
            assert_eq!(contacts[i], i32::from(s.contacts));
        }
        // The rest-kind names in field data, as VTK's ASCII string array.
        let text = String::from_utf8(out).unwrap();
        let codes: String = RestKind::ALL
            .iter()
            .map(|k| k.as_str().bytes().map(|b| format!("{b} ")).collect::<String>() + "0")
            .collect::<Vec<_>>()
            .join(" ");
        assert!(text.contains(&format!("format=\"ascii\">{codes}</Array>")), "{what}");
        assert!(text.contains(&format!("NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\"")));
    }
}

/// A strictly parsed LAMMPS dump: box flags and bounds, and the atom rows.
struct Dump {
    flags: String,
    bounds: [(f64, f64); 3],
    rows: Vec<(u64, u32, [f64; 5], u8, u16)>,
}

/// Parses one snapshot of `dump custom` with exactly the columns the writer promises.
fn parse_dump(text: &str) -> Dump {
    let mut lines = text.lines();
    let mut next = || lines.next().expect("truncated dump");
    assert_eq!(next(), "ITEM: TIMESTEP");
    assert_eq!(next().parse::<u64>().unwrap(), 0);
    assert_eq!(next(), "ITEM: NUMBER OF ATOMS");
    let n: usize = next().parse().unwrap();
    let flags = next().strip_prefix("ITEM: BOX BOUNDS ").expect("box bounds").to_string();
    let mut bounds = [(0.0, 0.0); 3];
    for b in &mut bounds {
        let v: Vec<f64> = next().split(' ').map(|t| t.parse().unwrap()).collect();
        assert_eq!(v.len(), 2);
        *b = (v[0], v[1]);
    }
    assert_eq!(next(), "ITEM: ATOMS id type x y z radius diameter rest contacts");
    let mut rows = Vec::with_capacity(n);
    for _ in 0..n {
        let f: Vec<&str> = next().split(' ').collect();
        assert_eq!(f.len(), 9, "{f:?}");
        let num = |k: usize| f[k].parse::<f64>().unwrap();
        rows.push((
            f[0].parse().unwrap(),
            f[1].parse().unwrap(),
            [num(2), num(3), num(4), num(5), num(6)],
            f[7].parse().unwrap(),
            f[8].parse().unwrap(),
        ));
    }
    assert!(lines.next().is_none(), "trailing lines");
    Dump { flags, bounds, rows }
}

#[test]
fn lammps_dump_parses_strictly_and_matches_the_csv_in_si_units() {
    for (what, p) in beds() {
        let mut out = Vec::new();
        write_lammps(&p, &mut out).unwrap();
        let d = parse_dump(std::str::from_utf8(&out).unwrap());
        let want = match p.boundary {
            Boundary::Periodic => "pp pp fm",
            Boundary::Walls => "ff ff fm",
        };
        assert_eq!(d.flags, want, "{what}");
        let m = 1e-6;
        assert_eq!(d.bounds[0].0, 0.0);
        assert!(close(d.bounds[0].1, p.lx * m) && close(d.bounds[1].1, p.ly * m));
        assert!(close(d.bounds[2].1, top(&p) * m) && d.bounds[2].1 > 0.0);
        let reference = via_csv(&p);
        assert_eq!(d.rows.len(), reference.len());
        for (i, (s, (id, ty, v, rest, contacts))) in reference.iter().zip(&d.rows).enumerate() {
            assert_eq!((*id, *ty), (i as u64 + 1, 1), "{what}");
            let expect = [s.center.x, s.center.y, s.center.z, s.radius, 2.0 * s.radius];
            for (a, b) in v.iter().zip(expect) {
                assert!(close(*a, b * m), "{what} sphere {i}: {a} vs {}", b * m);
            }
            assert_eq!((RestKind::ALL[*rest as usize], *contacts), (s.rest, s.contacts));
            // Inside the declared box.
            assert!(v[0] >= 0.0 && v[0] <= d.bounds[0].1 && v[2] <= d.bounds[2].1);
        }
    }
}

/// A strictly parsed extended XYZ frame: comment-line keys and the rows.
struct Xyz {
    keys: Vec<(String, String)>,
    rows: Vec<(String, [f64; 4], u64, u8, u16)>,
}

/// Splits the comment line into `key=value` pairs, values optionally double-quoted.
fn parse_keys(line: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = line.trim();
    while !rest.is_empty() {
        let (key, after) = rest.split_once('=').expect("key=value");
        assert!(!key.contains([' ', '"']), "bad key {key:?}");
        let (value, after) = if let Some(q) = after.strip_prefix('"') {
            let end = q.find('"').expect("closing quote");
            (&q[..end], &q[end + 1..])
        } else {
            after.split_once(' ').unwrap_or((after, ""))
        };
        out.push((key.to_string(), value.to_string()));
        rest = after.trim_start();
    }
    out
}

fn parse_xyz(text: &str) -> Xyz {
    let mut lines = text.lines();
    let n: usize = lines.next().unwrap().parse().unwrap();
    let keys = parse_keys(lines.next().unwrap());
    let props = &keys.iter().find(|(k, _)| k == "Properties").unwrap().1;
    // name:type:count triples; the row parser below expects exactly these.
    let triples: Vec<&str> = props.split(':').collect();
    assert_eq!(triples.len() % 3, 0);
    let columns: usize = triples.chunks(3).map(|t| t[2].parse::<usize>().unwrap()).sum();
    assert_eq!(props, powderbed::export::XYZ_PROPERTIES);
    let mut rows = Vec::with_capacity(n);
    for _ in 0..n {
        let f: Vec<&str> = lines.next().unwrap().split(' ').collect();
        assert_eq!(f.len(), columns);
        let num = |k: usize| f[k].parse::<f64>().unwrap();
        rows.push((
            f[0].to_string(),
            [num(1), num(2), num(3), num(4)],
            f[5].parse().unwrap(),
            f[6].parse().unwrap(),
            f[7].parse().unwrap(),
        ));
    }
    assert!(lines.next().is_none());
    Xyz { keys, rows }
}

#[test]
fn extended_xyz_parses_strictly_and_matches_the_csv_bit_for_bit() {
    for (what, p) in beds() {
        let mut out = Vec::new();
        write_xyz(&p, &mut out).unwrap();
        let x = parse_xyz(std::str::from_utf8(&out).unwrap());
        let key = |k: &str| x.keys.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str());
        let pbc = match p.boundary {
            Boundary::Periodic => "T T F",
            Boundary::Walls => "F F F",
        };
        assert_eq!(key("pbc"), Some(pbc), "{what}");
        assert_eq!(key("units"), Some("um"));
        let lattice: Vec<f64> =
            key("Lattice").unwrap().split(' ').map(|t| t.parse().unwrap()).collect();
        assert_eq!(lattice, [p.lx, 0.0, 0.0, 0.0, p.ly, 0.0, 0.0, 0.0, top(&p)]);
        let reference = via_csv(&p);
        assert_eq!(x.rows.len(), reference.len());
        for (i, (s, (sp, v, id, rest, contacts))) in reference.iter().zip(&x.rows).enumerate() {
            assert_eq!(sp, "X");
            // Micrometres, shortest round trip: the very bits.
            assert_eq!(*v, [s.center.x, s.center.y, s.center.z, s.radius], "{what} {i}");
            assert_eq!(*id, i as u64);
            assert_eq!((RestKind::ALL[*rest as usize], *contacts), (s.rest, s.contacts));
        }
    }
}

#[test]
fn formats_are_deterministic_and_named_by_the_one_list() {
    let p = deposited("periodic", 200);
    for f in powderbed::export::PACKING_FORMATS {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        f.write_packing(&p, &mut a).unwrap().unwrap();
        f.write_packing(&p, &mut b).unwrap().unwrap();
        assert_eq!(a, b, "{f:?}");
        let name = f.format_name().unwrap();
        assert_eq!(ResultFile::packing_format(name), Some(f));
    }
    assert_eq!(ResultFile::PackingVtp.name(), "packing.vtp");
    assert_eq!(ResultFile::PackingLammps.name(), "packing.dump");
    assert_eq!(ResultFile::PackingXyz.name(), "packing.xyz");
    assert_eq!(ResultFile::packing_format("pdb"), None);
}

/// A small spread bed (three layers of 20 um): melted (the last layer on its substrate) or
/// not (every layer on the floor).
fn spread(melt: bool) -> Packing {
    let spec = crate::support::spec(&format!(
        r#"{{"psd":{{"kind":"uniform","min_um":8,"max_um":16}},"box":{{"x_um":80,"y_um":80}},
            "spread":{{"layer_um":20,"layers":3,"melt":{melt}}},"seed":5}}"#
    ));
    let out = powderbed::job::run_job(&spec, 5, None, &mut powderbed::engine::NoObserver)
        .expect("job runs");
    let p = out.packing;
    assert_eq!(p.layers.len(), p.spheres.len());
    assert!(!p.spheres.is_empty());
    if melt {
        assert!(p.substrate_um > 0.0 && p.layers.iter().all(|&n| n == 3));
    } else {
        assert_eq!(p.substrate_um, 0.0);
        assert_eq!((p.layers.iter().min(), p.layers.iter().max()), (Some(&1), Some(&3)));
    }
    p
}

#[test]
fn a_spread_beds_layers_and_substrate_are_in_every_format() {
    for melt in [true, false] {
        let p = spread(melt);
        let what = format!("melt {melt}");
        let n = p.spheres.len();

        // VTK: a `layer` point array, the substrate in field data.
        let mut out = Vec::new();
        write_vtp(&p, &mut out).unwrap();
        let vtk = vtkio::Vtk::parse_xml(out.as_slice()).unwrap_or_else(|e| panic!("{what}: {e:?}"));
        let DataSet::PolyData { pieces, .. } = vtk.data else { panic!("{what}: not PolyData") };
        let Piece::Inline(piece) = pieces.into_iter().next().unwrap() else { panic!() };
        let layer: Vec<i32> = piece
            .data
            .point
            .iter()
            .find_map(|a| match a {
                Attribute::DataArray(d) if d.name == "layer" => Some(d.data.clone()),
                _ => None,
            })
            .expect("a layer array")
            .into_vec()
            .unwrap();
        assert_eq!(layer, p.layers.iter().map(|&l| l as i32).collect::<Vec<_>>(), "{what}");
        let text = String::from_utf8(out).unwrap();
        let field = format!(
            "Name=\"substrate_um\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
            p.substrate_um
        );
        assert!(text.contains(&field), "{what}");

        // LAMMPS: `layer` and `substrate` columns (metres).
        let mut out = Vec::new();
        write_lammps(&p, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let mut lines = text.lines().skip_while(|l| !l.starts_with("ITEM: ATOMS"));
        assert_eq!(
            lines.next(),
            Some("ITEM: ATOMS id type x y z radius diameter rest contacts layer substrate")
        );
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(' ').collect()).collect();
        assert_eq!(rows.len(), n, "{what}");
        for (row, &l) in rows.iter().zip(&p.layers) {
            assert_eq!(row.len(), 11);
            assert_eq!(row[9].parse::<u32>().unwrap(), l);
            assert!(close(row[10].parse::<f64>().unwrap(), p.substrate_um * 1e-6), "{what}");
        }

        // Extended XYZ: a `layer:I:1` property and the substrate key, the very bits.
        let mut out = Vec::new();
        write_xyz(&p, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let mut lines = text.lines().skip(1);
        let keys = parse_keys(lines.next().unwrap());
        let key = |k: &str| keys.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone());
        assert_eq!(key("Properties").as_deref(), Some(powderbed::export::XYZ_PROPERTIES_LAYERS));
        let substrate: f64 = key("substrate_um").expect("substrate_um").parse().unwrap();
        assert_eq!(substrate.to_bits(), p.substrate_um.to_bits(), "{what}");
        let layers: Vec<u32> =
            lines.map(|l| l.rsplit(' ').next().unwrap().parse().unwrap()).collect();
        assert_eq!(layers, p.layers, "{what}");

        // JSON: the substrate at the top, a `layer` per sphere.
        let mut out = Vec::new();
        powderbed::export::write_packing_json(&p, &mut out).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
        assert_eq!(v["substrate_um"].as_f64(), Some(p.substrate_um), "{what}");
        let layers: Vec<u64> =
            v["spheres"].as_array().unwrap().iter().map(|s| s["layer"].as_u64().unwrap()).collect();
        assert_eq!(layers, p.layers.iter().map(|&l| u64::from(l)).collect::<Vec<_>>());

        // The CSV reads back the layers.
        let mut csv = Vec::new();
        write_packing_csv(&p, &mut csv).unwrap();
        assert_eq!(read_packing_csv(csv.as_slice()).ok().unwrap().1, p.layers);
    }
}

#[test]
fn a_poured_beds_formats_name_no_layer_and_no_substrate() {
    let p = deposited("periodic", 100);
    for f in powderbed::export::PACKING_FORMATS {
        let mut out = Vec::new();
        f.write_packing(&p, &mut out).unwrap().unwrap();
        let text = String::from_utf8_lossy(&out);
        assert!(!text.contains("layer") && !text.contains("substrate"), "{f:?}");
    }
}
