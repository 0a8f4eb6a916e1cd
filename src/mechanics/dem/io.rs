//! DEM state I/O: a YADE state (packing text + contacts CSV, as in
//! tests/fixtures/yade-mech) and porestudy's own text state format.
//!
//! Own format (`porestudy-dem-state 1`, whitespace-separated, floats in shortest round-trip
//! form so a written state reads back bit for bit):
//! ```text
//! porestudy-dem-state 1
//! law <linear | hertz-mindlin>                          (optional; absent = linear)
//! material sphere <young> <ks_kn> <friction_deg> <density>
//! material wall <young> <ks_kn> <friction_deg> <density>
//! wall <id 0..5> <pos> <vel> <fixed | velocity V | stress S> <perm fx fy fz>     (6 lines)
//! spheres <n>
//! <x y z  r  mass inertia  vx vy vz  wx wy wz  perm fx fy fz  blocked>          (n lines)
//! contacts <m>
//! <id1 id2  kn ks tan_phi  nx ny nz  delta  cx cy cz  fn_x fn_y fn_z  fs_x fs_y fs_z>  (m lines)
//! ```
//! Ids are YADE body ids (walls 0–5, sphere k = 6 + k); forces act on body 2. The `law` line
//! names the contact law (`ContactLaw`); it is written only for a law other than the linear
//! one, so files of the linear law are those written before the line existed. Under
//! Hertz–Mindlin `ks_kn` is YADE's `poisson` (Poisson's ratio) and the contacts' `kn ks` are
//! kno, kso (N·m^-3/2).

use super::contact_law::{sphere_sphere_geom, wall_sphere_geom, ContactLaw};
use super::state::{Contact, DemState, Material, WallControl, N_WALLS};
use super::{DemError, V3};
use crate::packing::io::{parse as parse_packing, Format};
use std::fmt::Write as _;
use std::path::Path;

fn read_text(path: &Path) -> Result<String, DemError> {
    std::fs::read_to_string(path).map_err(|source| DemError::Io {
        file: path.display().to_string(),
        source,
    })
}

/// Reads a YADE state: the packing file (header box = wall inner faces, `x y z r` lines) and
/// the contacts CSV (`id1,id2,fn_x..z,fs_x..z,cp_x..z,penetration_depth,kn,ks`). Stiffnesses,
/// normal and shear forces come from the CSV (YADE fixes kn, ks at creation, decision D3);
/// normals are recomputed from the positions; tan φ from the materials (dem.md §3). Spheres
/// are at rest with mass and inertia from `sphere_mat.density` (dem.md §1).
pub fn read_yade(
    packing: &Path,
    contacts: &Path,
    sphere_mat: Material,
    wall_mat: Material,
) -> Result<DemState, DemError> {
    let ptext = read_text(packing)?;
    let ctext = read_text(contacts)?;
    parse_yade(
        &ptext,
        &packing.display().to_string(),
        &ctext,
        &contacts.display().to_string(),
        sphere_mat,
        wall_mat,
    )
}

/// [`read_yade`] on text; the names are used in error messages.
pub fn parse_yade(
    packing_text: &str,
    packing_name: &str,
    contacts_text: &str,
    contacts_name: &str,
    sphere_mat: Material,
    wall_mat: Material,
) -> Result<DemState, DemError> {
    sphere_mat.validate("sphere_mat")?;
    wall_mat.validate("wall_mat")?;
    let p =
        parse_packing(packing_text, packing_name, Format::Text).map_err(|e| DemError::Parse {
            file: packing_name.into(),
            line: 0,
            reason: e.to_string(),
        })?;
    let mut st = DemState::new_box(p.bbox.min, p.bbox.max, sphere_mat, wall_mat);
    for (c, &r) in p.centers.iter().zip(&p.radii) {
        st.spheres
            .push(V3::new(c[0], c[1], c[2]), r, sphere_mat.density);
    }
    let nb = st.spheres.len() + N_WALLS;
    let perr = |line: usize, reason: String| DemError::Parse {
        file: contacts_name.into(),
        line,
        reason,
    };
    const HEADER: &str =
        "id1,id2,fn_x,fn_y,fn_z,fs_x,fs_y,fs_z,cp_x,cp_y,cp_z,penetration_depth,kn,ks";
    let mut lines = contacts_text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim() == HEADER => {}
        other => {
            return Err(perr(
                1,
                format!(
                    "expected header `{HEADER}`, found `{}`",
                    other.map(|(_, l)| l).unwrap_or("")
                ),
            ))
        }
    }
    let ts = sphere_mat.friction_deg.to_radians().tan();
    let tw = sphere_mat
        .friction_deg
        .min(wall_mat.friction_deg)
        .to_radians()
        .tan();
    let names: Vec<&str> = HEADER.split(',').collect();
    for (i, raw) in lines {
        let l = raw.trim();
        if l.is_empty() {
            continue;
        }
        let f: Vec<&str> = l.split(',').collect();
        if f.len() != 14 {
            return Err(perr(
                i + 1,
                format!("expected 14 fields, found {}", f.len()),
            ));
        }
        let mut id = [0u32; 2];
        for k in 0..2 {
            id[k] = f[k]
                .trim()
                .parse::<u32>()
                .ok()
                .filter(|&v| (v as usize) < nb)
                .ok_or_else(|| {
                    perr(
                        i + 1,
                        format!("{} = `{}` is not a body id below {nb}", names[k], f[k]),
                    )
                })?;
        }
        let mut v = [0.0f64; 12];
        for k in 0..12 {
            v[k] = f[k + 2]
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    perr(
                        i + 1,
                        format!("{} = `{}` is not a finite number", names[k + 2], f[k + 2]),
                    )
                })?;
        }
        let (mut a, mut b) = (id[0], id[1]);
        let mut sgn = 1.0;
        if a > b {
            (a, b) = (b, a);
            sgn = -1.0;
        }
        if a == b || (b as usize) < N_WALLS {
            return Err(perr(
                i + 1,
                format!(
                    "pair ({}, {}) is not a wall–sphere or sphere–sphere pair",
                    id[0], id[1]
                ),
            ));
        }
        let k2 = b as usize - N_WALLS;
        let g = if (a as usize) < N_WALLS {
            wall_sphere_geom(
                &st.walls[a as usize],
                &st.spheres.pos[k2],
                st.spheres.radius[k2],
            )
        } else {
            let k1 = a as usize - N_WALLS;
            sphere_sphere_geom(
                &st.spheres.pos[k1],
                st.spheres.radius[k1],
                &st.spheres.pos[k2],
                st.spheres.radius[k2],
            )
        };
        let (kn, ks) = (v[10], v[11]);
        if !(kn > 0.0 && ks >= 0.0) {
            return Err(perr(
                i + 1,
                format!("kn = {kn}, ks = {ks}: need kn > 0, ks ≥ 0"),
            ));
        }
        st.contacts.push(Contact {
            id1: a,
            id2: b,
            kn,
            ks,
            tan_phi: if (a as usize) < N_WALLS { tw } else { ts },
            normal: g.normal,
            delta: v[9],
            point: V3::new(v[6], v[7], v[8]),
            fn_: V3::new(v[0], v[1], v[2]) * sgn,
            fs: V3::new(v[3], v[4], v[5]) * sgn,
        });
    }
    st.contacts.sort_by_key(|c| (c.id1, c.id2));
    for w in st.contacts.windows(2) {
        if (w[0].id1, w[0].id2) == (w[1].id1, w[1].id2) {
            return Err(perr(
                0,
                format!("duplicate contact ({}, {})", w[0].id1, w[0].id2),
            ));
        }
    }
    st.validate()?;
    Ok(st)
}

fn v3(s: &mut String, v: &V3) {
    let _ = write!(s, " {:e} {:e} {:e}", v.x, v.y, v.z);
}

/// The state in the own format (module docs).
pub fn to_string(st: &DemState) -> String {
    let mut s = String::from("porestudy-dem-state 1\n");
    if st.law != ContactLaw::Linear {
        let _ = writeln!(s, "law {}", st.law);
    }
    for (name, m) in [("sphere", &st.sphere_mat), ("wall", &st.wall_mat)] {
        let _ = writeln!(
            s,
            "material {name} {:e} {:e} {:e} {:e}",
            m.young, m.ks_kn, m.friction_deg, m.density
        );
    }
    for (id, w) in st.walls.iter().enumerate() {
        let ctl = match w.control {
            WallControl::Fixed => "fixed".to_string(),
            WallControl::Velocity(v) => format!("velocity {v:e}"),
            WallControl::Stress(g) => format!("stress {g:e}"),
        };
        let _ = write!(s, "wall {id} {:e} {:e} {ctl}", w.pos, w.vel);
        v3(&mut s, &w.perm_force);
        s.push('\n');
    }
    let sp = &st.spheres;
    let _ = writeln!(s, "spheres {}", sp.len());
    for k in 0..sp.len() {
        let p = &sp.pos[k];
        let _ = write!(
            s,
            "{:e} {:e} {:e} {:e} {:e} {:e}",
            p.x, p.y, p.z, sp.radius[k], sp.mass[k], sp.inertia[k]
        );
        v3(&mut s, &sp.vel[k]);
        v3(&mut s, &sp.angvel[k]);
        v3(&mut s, &sp.perm_force[k]);
        let _ = writeln!(s, " {}", sp.blocked[k]);
    }
    let _ = writeln!(s, "contacts {}", st.contacts.len());
    for c in &st.contacts {
        let _ = write!(
            s,
            "{} {} {:e} {:e} {:e}",
            c.id1, c.id2, c.kn, c.ks, c.tan_phi
        );
        v3(&mut s, &c.normal);
        let _ = write!(s, " {:e}", c.delta);
        v3(&mut s, &c.point);
        v3(&mut s, &c.fn_);
        v3(&mut s, &c.fs);
        s.push('\n');
    }
    s
}

/// Writes the own format.
pub fn write(st: &DemState, path: &Path) -> Result<(), DemError> {
    std::fs::write(path, to_string(st)).map_err(|source| DemError::Io {
        file: path.display().to_string(),
        source,
    })
}

/// Reads the own format.
pub fn read(path: &Path) -> Result<DemState, DemError> {
    parse(&read_text(path)?, &path.display().to_string())
}

struct Lines<'a> {
    it: std::iter::Enumerate<std::str::Lines<'a>>,
    file: &'a str,
    line: usize,
}

impl<'a> Lines<'a> {
    fn err(&self, reason: String) -> DemError {
        DemError::Parse {
            file: self.file.into(),
            line: self.line,
            reason,
        }
    }
    fn next(&mut self, what: &str) -> Result<Vec<&'a str>, DemError> {
        loop {
            match self.it.next() {
                None => return Err(self.err(format!("unexpected end of file: expected {what}"))),
                Some((i, l)) => {
                    self.line = i + 1;
                    let l = l.trim();
                    if !l.is_empty() && !l.starts_with('#') {
                        return Ok(l.split_whitespace().collect());
                    }
                }
            }
        }
    }
    fn f64(&self, tok: &[&str], k: usize, name: &str) -> Result<f64, DemError> {
        tok.get(k)
            .and_then(|t| t.parse::<f64>().ok())
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                self.err(format!(
                    "field {name} (column {}) = `{}` is not a finite number",
                    k + 1,
                    tok.get(k).copied().unwrap_or("")
                ))
            })
    }
    fn usize(&self, tok: &[&str], k: usize, name: &str) -> Result<usize, DemError> {
        tok.get(k)
            .and_then(|t| t.parse::<usize>().ok())
            .ok_or_else(|| {
                self.err(format!(
                    "field {name} (column {}) = `{}` is not a non-negative integer",
                    k + 1,
                    tok.get(k).copied().unwrap_or("")
                ))
            })
    }
    fn v3(&self, tok: &[&str], k: usize, name: &str) -> Result<V3, DemError> {
        Ok(V3::new(
            self.f64(tok, k, &format!("{name}.x"))?,
            self.f64(tok, k + 1, &format!("{name}.y"))?,
            self.f64(tok, k + 2, &format!("{name}.z"))?,
        ))
    }
    fn expect(&self, tok: &[&str], n: usize, what: &str) -> Result<(), DemError> {
        if tok.len() != n {
            return Err(self.err(format!("{what}: expected {n} fields, found {}", tok.len())));
        }
        Ok(())
    }
}

/// Parses the own format; `file` names the source in errors.
pub fn parse(text: &str, file: &str) -> Result<DemState, DemError> {
    let mut l = Lines {
        it: text.lines().enumerate(),
        file,
        line: 0,
    };
    let t = l.next("the header `porestudy-dem-state 1`")?;
    if t != ["porestudy-dem-state", "1"] {
        return Err(l.err(format!(
            "expected header `porestudy-dem-state 1`, found `{}`",
            t.join(" ")
        )));
    }
    let mut mats = Vec::new();
    let mut law = ContactLaw::Linear;
    let mut first = Some(l.next("`law …` or `material sphere …`")?);
    if first.as_ref().and_then(|t| t.first()) == Some(&"law") {
        let t = first.take().unwrap_or_default();
        l.expect(&t, 2, "law line")?;
        law = ContactLaw::from_name(t[1]).ok_or_else(|| {
            l.err(format!(
                "law = `{}`: expected {}",
                t[1],
                ContactLaw::names()
            ))
        })?;
    }
    for name in ["sphere", "wall"] {
        let t = match first.take() {
            Some(t) => t,
            None => l.next(&format!("`material {name} …`"))?,
        };
        l.expect(&t, 6, "material line")?;
        if t[0] != "material" || t[1] != name {
            return Err(l.err(format!(
                "expected `material {name} …`, found `{}`",
                t.join(" ")
            )));
        }
        mats.push(Material {
            young: l.f64(&t, 2, "young")?,
            ks_kn: l.f64(&t, 3, "ks_kn")?,
            friction_deg: l.f64(&t, 4, "friction_deg")?,
            density: l.f64(&t, 5, "density")?,
        });
    }
    let mut st = DemState::new_box([0.0; 3], [1.0; 3], mats[0], mats[1]);
    st.law = law;
    for id in 0..N_WALLS {
        let t = l.next(&format!("`wall {id} …`"))?;
        if t.first() != Some(&"wall") || l.usize(&t, 1, "id")? != id {
            return Err(l.err(format!("expected `wall {id} …`, found `{}`", t.join(" "))));
        }
        let (control, k) = match t.get(4).copied() {
            Some("fixed") => (WallControl::Fixed, 5),
            Some("velocity") => (WallControl::Velocity(l.f64(&t, 5, "velocity")?), 6),
            Some("stress") => (WallControl::Stress(l.f64(&t, 5, "stress")?), 6),
            other => {
                return Err(l.err(format!(
                    "wall control = `{}`: expected fixed, velocity V or stress S",
                    other.unwrap_or("")
                )))
            }
        };
        l.expect(&t, k + 3, "wall line")?;
        let w = &mut st.walls[id];
        w.pos = l.f64(&t, 2, "pos")?;
        w.vel = l.f64(&t, 3, "vel")?;
        w.control = control;
        w.perm_force = l.v3(&t, k, "perm_force")?;
    }
    let t = l.next("`spheres <n>`")?;
    l.expect(&t, 2, "spheres line")?;
    if t[0] != "spheres" {
        return Err(l.err(format!("expected `spheres <n>`, found `{}`", t.join(" "))));
    }
    let n = l.usize(&t, 1, "n")?;
    let sp = &mut st.spheres;
    for _ in 0..n {
        let t = l.next("a sphere line")?;
        l.expect(&t, 16, "sphere line")?;
        sp.pos.push(l.v3(&t, 0, "pos")?);
        sp.radius.push(l.f64(&t, 3, "r")?);
        sp.mass.push(l.f64(&t, 4, "mass")?);
        sp.inertia.push(l.f64(&t, 5, "inertia")?);
        sp.vel.push(l.v3(&t, 6, "vel")?);
        sp.angvel.push(l.v3(&t, 9, "angvel")?);
        sp.perm_force.push(l.v3(&t, 12, "perm_force")?);
        let b = l.usize(&t, 15, "blocked")?;
        if b > 63 {
            return Err(l.err(format!("field blocked = {b}: a 6-bit mask (0..=63)")));
        }
        sp.blocked.push(b as u8);
    }
    let t = l.next("`contacts <m>`")?;
    l.expect(&t, 2, "contacts line")?;
    if t[0] != "contacts" {
        return Err(l.err(format!("expected `contacts <m>`, found `{}`", t.join(" "))));
    }
    let m = l.usize(&t, 1, "m")?;
    for _ in 0..m {
        let t = l.next("a contact line")?;
        l.expect(&t, 18, "contact line")?;
        let id1 = l.usize(&t, 0, "id1")?;
        let id2 = l.usize(&t, 1, "id2")?;
        st.contacts.push(Contact {
            id1: u32::try_from(id1).map_err(|_| l.err(format!("id1 = {id1} too large")))?,
            id2: u32::try_from(id2).map_err(|_| l.err(format!("id2 = {id2} too large")))?,
            kn: l.f64(&t, 2, "kn")?,
            ks: l.f64(&t, 3, "ks")?,
            tan_phi: l.f64(&t, 4, "tan_phi")?,
            normal: l.v3(&t, 5, "normal")?,
            delta: l.f64(&t, 8, "delta")?,
            point: l.v3(&t, 9, "point")?,
            fn_: l.v3(&t, 12, "fn")?,
            fs: l.v3(&t, 15, "fs")?,
        });
    }
    st.validate().map_err(|e| DemError::Parse {
        file: file.into(),
        line: 0,
        reason: e.to_string(),
    })?;
    Ok(st)
}
