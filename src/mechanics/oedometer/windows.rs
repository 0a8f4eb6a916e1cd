//! Boundary-free estimators and the fluid-load budget of a step (issue 25, Deliver 1).
//!
//! **Windows.** Window k leaves out k mean diameters D̄ (number mean) at the top and at the
//! bottom of the reference box: its spheres are those whose reference centre lies in
//! [y_bot + k·D̄, y_top − k·D̄]. k = 0 is the box itself, measured as before (wall strain, box
//! volume; `MechStep::eps11`, `chi_macro`, `chi_micro`). For k ≥ 1:
//! * σ^c_11 of the window in the thesis's form (eqs. 6.5–6.6): Σ of the per-sphere moments
//!   S_p,yy = Σ_c f_y (x_c,y − x_p,y) of its spheres over Σ of their power-cell volumes;
//! * ε11 of the window from the sphere displacements: minus the least-squares slope of u_y
//!   against y over the window's spheres that have contacts (contactless spheres move under
//!   their own load and carry no strain). The slope over all the window's spheres, rather than
//!   two slabs at its ends, uses every sphere, so its noise falls as the window grows; for an
//!   affine field both are the strain;
//! * the window's modulus from the same top-stress probe as the box's: E_k = −Δσ^c_k/ε_k
//!   under the probe (compression positive), so χ^M_k = E_k·ε_k/pc and χ^m_k = −Δσ^c_k/pc
//!   compare one window's stress and strain.
//!
//! **Budget** (derived here from the first-moment identity, research/dem.md §11.3, applied to
//! the spheres W of a window in equilibrium): Σ_{p∈W} S_p = Σ_{links into W} f ⊗ x_c +
//! Σ_{p∈W} F_p ⊗ x_p, the links being the contacts (and quasi-static seats) between a sphere
//! of W and a body outside it. With D the downward load entering W (the fluid loads on its
//! spheres and the links from above) at the centroid height y_in, and the links from below
//! at y_out, −ΔS_W,yy = D·(y_in − y_out) up to the links to the lateral walls, so with the
//! suction s = pc on the section A (s·A is Terzaghi's load) and H_k = V_k/A:
//!   χ^m_k = φ_k·ℓ_k,  φ_k = D/(s·A),  ℓ_k = (y_in − y_out)/H_k,
//!   1 − χ^m_k = (1 − φ_k) + φ_k·(1 − ℓ_k)  (lost load + lever).
//! The lost load is what never reaches the window's spheres: the vertical fluid force the
//! model puts on the lateral walls, the loads on spheres outside the contact network
//! (rattlers) and the loads on spheres below the window. The per-step shares of s·A:
//! [`LoadBudget`].

use super::reference::Reference;
use super::{TOP, Y};
use crate::mechanics::dem::{DemState, N_WALLS, V3};

/// The bottom wall (y_min).
pub const BOTTOM: usize = 2;
/// Depths k (in mean diameters) of the interior windows; k = 0 is the box.
pub const WINDOW_DEPTHS: [u32; 3] = [1, 2, 3];

/// A window of the reference state ([module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    /// Depth k (mean diameters left out at the top and at the bottom).
    pub k: u32,
    /// Bounds of the sphere centres (m).
    pub y_lo: f64,
    pub y_hi: f64,
    /// Σ of the power-cell volumes of its spheres (m³).
    pub volume: f64,
    /// Its spheres (by reference centre).
    member: Vec<bool>,
}

impl Window {
    /// Window `k` of `state`: centres in [y_bot + k·d, y_top − k·d], `cells` the power-cell
    /// volumes of the spheres.
    pub(super) fn new(state: &DemState, cells: &[f64], d_mean: f64, k: u32) -> Self {
        let y_lo = state.walls[BOTTOM].pos + f64::from(k) * d_mean;
        let y_hi = state.walls[TOP].pos - f64::from(k) * d_mean;
        let member: Vec<bool> = state
            .spheres
            .pos
            .iter()
            .map(|x| x.y >= y_lo && x.y <= y_hi)
            .collect();
        let volume = member
            .iter()
            .zip(cells)
            .filter(|(m, _)| **m)
            .map(|(_, v)| v)
            .sum();
        Window {
            k,
            y_lo,
            y_hi,
            volume,
            member,
        }
    }
    /// Whether sphere `p` is in the window.
    pub fn contains(&self, p: usize) -> bool {
        self.member[p]
    }
}

/// What a solver reached, as the windows read it: per sphere the change of the yy moment and
/// the vertical displacement from the reference, the spheres in the contact network, and the
/// changes of the link forces.
pub(super) struct Response {
    /// ΔS_p,yy = Δ Σ_c f_y (x_c,y − x_p,y) (branches at the positions of each configuration).
    pub dm_yy: Vec<f64>,
    /// Δu of each sphere (m) and of the top wall along y.
    pub du: Vec<V3>,
    pub du_wall: f64,
    /// Spheres with a contact (or a seat) in the solved configuration: their loads are carried.
    pub carried: Vec<bool>,
    /// Spheres with a contact: those the strain fit uses.
    pub contacted: Vec<bool>,
    /// Link force changes: (id1, id2, Δf on body id2, contact point).
    pub links: Vec<(u32, u32, V3, V3)>,
    /// Sphere positions of the loads (the configuration the fluid forces act in).
    pub pos: Vec<V3>,
}

/// Adds the yy moments of link `(id1, id2, f on id2, x_c)` at positions `pos` to `m`.
fn add_moment(m: &mut [f64], link: &(u32, u32, V3, V3), pos: &[V3], sign: f64) {
    let (id1, id2, f, x) = *link;
    let k2 = id2 as usize - N_WALLS;
    m[k2] += sign * f.y * (x.y - pos[k2].y);
    if (id1 as usize) >= N_WALLS {
        let k1 = id1 as usize - N_WALLS;
        m[k1] -= sign * f.y * (x.y - pos[k1].y);
    }
}

fn links_of(st: &DemState, sign: f64) -> impl Iterator<Item = (u32, u32, V3, V3)> + '_ {
    st.contacts
        .iter()
        .map(move |c| (c.id1, c.id2, sign * (c.fn_ + c.fs), c.point))
}

fn contact_flags(st: &DemState) -> Vec<bool> {
    let mut f = vec![false; st.spheres.len()];
    for c in &st.contacts {
        for id in [c.id1, c.id2] {
            if let Some(k) = (id as usize).checked_sub(N_WALLS) {
                f[k] = true;
            }
        }
    }
    f
}

impl Response {
    /// The elastic increment of the reference network: contact force changes `dforce` (on
    /// body 2, contact order), sphere displacements `du`, and the seats `seats` (body, sphere,
    /// force λn on the body at the point).
    pub(super) fn elastic(
        reference: &DemState,
        dforce: &[V3],
        du: &[V3],
        du_wall: f64,
        seats: &[crate::mechanics::dem::seat::Seat],
    ) -> Self {
        let pos = &reference.spheres.pos;
        let mut links: Vec<_> = reference
            .contacts
            .iter()
            .zip(dforce)
            .map(|(c, d)| (c.id1, c.id2, *d, c.point))
            .collect();
        let contacted = contact_flags(reference);
        let mut carried = contacted.clone();
        for st in seats {
            links.push((
                st.body,
                (st.sphere + N_WALLS) as u32,
                -st.lambda * st.normal,
                st.point,
            ));
            carried[st.sphere] = true;
        }
        let mut dm_yy = vec![0.0; pos.len()];
        for l in &links {
            add_moment(&mut dm_yy, l, pos, 1.0);
        }
        Response {
            dm_yy,
            du: du.to_vec(),
            du_wall,
            carried,
            contacted,
            links,
            pos: pos.clone(),
        }
    }

    /// A state `now` reached along the load path against the reference `r0`: its contacts
    /// minus the reference's (each at its own configuration's positions).
    pub(super) fn path(r0: &DemState, now: &DemState) -> Self {
        let mut dm_yy = vec![0.0; now.spheres.len()];
        let links_now: Vec<_> = links_of(now, 1.0).collect();
        for l in &links_now {
            add_moment(&mut dm_yy, l, &now.spheres.pos, 1.0);
        }
        let links_ref: Vec<_> = links_of(r0, -1.0).collect();
        for l in &links_ref {
            add_moment(&mut dm_yy, l, &r0.spheres.pos, 1.0);
        }
        let contacted = contact_flags(now);
        Response {
            dm_yy,
            du: now
                .spheres
                .pos
                .iter()
                .zip(&r0.spheres.pos)
                .map(|(a, b)| a - b)
                .collect(),
            du_wall: now.walls[TOP].pos - r0.walls[TOP].pos,
            carried: contacted.clone(),
            contacted,
            links: links_now.into_iter().chain(links_ref).collect(),
            pos: now.spheres.pos.clone(),
        }
    }

    /// ΔΣ_{p∈W} S_p,yy (N·m).
    fn moment(&self, w: &Window) -> f64 {
        self.dm_yy
            .iter()
            .enumerate()
            .filter(|(p, _)| w.contains(*p))
            .map(|(_, m)| m)
            .sum()
    }

    /// ε11 of the window: minus the least-squares slope of u_y against the reference y over
    /// its spheres with contacts (module docs); NaN with fewer than two.
    fn strain(&self, w: &Window, y_ref: &[V3]) -> f64 {
        let pts: Vec<(f64, f64)> = (0..self.du.len())
            .filter(|&p| w.contains(p) && self.contacted[p])
            .map(|p| (y_ref[p].y, self.du[p].y))
            .collect();
        let n = pts.len() as f64;
        if pts.len() < 2 {
            return f64::NAN;
        }
        let (my, mu) = pts
            .iter()
            .fold((0.0, 0.0), |(a, b), (y, u)| (a + y / n, b + u / n));
        let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), (y, u)| {
            (a + (y - my) * (u - mu), b + (y - my) * (y - my))
        });
        -sxy / sxx
    }
}

/// Where the body on the other side of a link sits relative to a window.
enum Side {
    Inside,
    Above,
    Below,
    Lateral,
}

fn side_of(id: u32, w: &Window, y_ref: &[V3]) -> Side {
    match id as usize {
        TOP => Side::Above,
        BOTTOM => Side::Below,
        b if b < N_WALLS => Side::Lateral,
        b => {
            let p = b - N_WALLS;
            if w.contains(p) {
                Side::Inside
            } else if y_ref[p].y > w.y_hi {
                Side::Above
            } else {
                Side::Below
            }
        }
    }
}

/// One window's records at one step (k ≥ 1; k = 0 is the box's `MechStep` fields).
#[derive(Debug, Clone, PartialEq)]
pub struct WindowStep {
    pub k: u32,
    /// Δσ^c_11 of the window (Pa, tension positive): ΔΣ S_p,yy / V_k.
    pub dsig_yy: f64,
    /// The same from the first-moment identity on the window (links into it + its loads).
    pub dsig_yy_identity: f64,
    /// ε11 of the window (compression positive).
    pub eps: f64,
    /// φ_k: the downward load entering the window over s·A; and the lever term φ_k·(1 − ℓ_k).
    pub phi: f64,
    pub lever: f64,
    /// Share of s·A on spheres below the window (loads that never cross it).
    pub below: f64,
}

/// The load of step k as the windows read it: fluid forces `f` on every body (vertex order),
/// the suction `pc` and the section `area`.
pub(super) struct StepLoad<'a> {
    pub f: &'a [[f64; 3]],
    pub pc: f64,
    pub area: f64,
}

/// Measures `w` (k ≥ 1 or the box with `height` = h0) on `resp` under `load`. `y_ref`: the
/// reference positions (window membership, strain fit); `height`: the window's H_k.
pub(super) fn measure(
    w: &Window,
    resp: &Response,
    load: &StepLoad,
    y_ref: &[V3],
    height: f64,
) -> WindowStep {
    let sa = load.pc * load.area;
    let fy = |p: usize| load.f[N_WALLS + p][Y];
    // Loads on the window's carried spheres (downward positive) and their moment.
    let (mut down, mut down_y, mut id_m, mut below) = (0.0, 0.0, 0.0, 0.0);
    for (p, _) in resp.carried.iter().enumerate().filter(|(_, c)| **c) {
        if w.contains(p) {
            down -= fy(p);
            down_y -= fy(p) * resp.pos[p].y;
            id_m += fy(p) * resp.pos[p].y;
        } else if y_ref[p].y < w.y_lo {
            below -= fy(p);
        }
    }
    let (mut up, mut up_y) = (0.0, 0.0);
    for &(id1, id2, f2, x) in &resp.links {
        // The force on the window's sphere and the body on the other side.
        let in1 = (id1 as usize) >= N_WALLS && w.contains(id1 as usize - N_WALLS);
        let in2 = w.contains(id2 as usize - N_WALLS);
        let (f, other) = match (in1, in2) {
            (false, true) => (f2, id1),
            (true, false) => (-f2, id2),
            _ => continue,
        };
        id_m += f.y * x.y;
        match side_of(other, w, y_ref) {
            Side::Above => {
                down -= f.y;
                down_y -= f.y * x.y;
            }
            Side::Below => {
                up += f.y;
                up_y += f.y * x.y;
            }
            Side::Lateral | Side::Inside => {}
        }
    }
    let volume = if w.k == 0 {
        height * load.area
    } else {
        w.volume
    };
    let dsig_yy = resp.moment(w) / volume;
    let (phi, lever) = if sa != 0.0 && down != 0.0 && up != 0.0 {
        let ell = (down_y / down - up_y / up) / height;
        (down / sa, down / sa * (1.0 - ell))
    } else {
        (f64::NAN, f64::NAN)
    };
    WindowStep {
        k: w.k,
        dsig_yy,
        dsig_yy_identity: id_m / volume,
        eps: resp.strain(w, y_ref),
        phi,
        lever,
        below: if sa != 0.0 { below / sa } else { f64::NAN },
    }
}

/// The shares of Terzaghi's load s·A (s = pc, A the section) of one step's vertical fluid
/// forces (downward positive), and the depth of the load's centroid.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadBudget {
    /// On the spheres whose load the contact network carries, and on the others (rattlers).
    pub spheres: f64,
    pub rattlers: f64,
    /// On the lateral walls (x and z walls: their vertical force), the top and the bottom wall.
    pub lateral: f64,
    pub top: f64,
    pub bottom: f64,
    /// Depth of the centroid of the sphere loads below the top wall, in mean diameters.
    pub depth: f64,
    /// The box as window k = 0: φ_0 (carried load over s·A) and its lever term φ_0·(1 − ℓ_0).
    pub phi: f64,
    pub lever: f64,
}

/// The budget of `load` on `resp` (positions of the loads) for a box with top wall at `y_top`.
pub(super) fn budget(resp: &Response, load: &StepLoad, y_top: f64, d_mean: f64) -> LoadBudget {
    let sa = load.pc * load.area;
    if sa == 0.0 {
        return LoadBudget {
            depth: f64::NAN,
            ..Default::default()
        };
    }
    let mut b = LoadBudget::default();
    let (mut all, mut all_y) = (0.0, 0.0);
    for (p, x) in resp.pos.iter().enumerate() {
        let d = -load.f[N_WALLS + p][Y];
        if resp.carried[p] {
            b.spheres += d / sa;
        } else {
            b.rattlers += d / sa;
        }
        all += d;
        all_y += d * x.y;
    }
    for (w, fw) in load.f[..N_WALLS].iter().enumerate() {
        let d = -fw[Y] / sa;
        match w {
            TOP => b.top += d,
            BOTTOM => b.bottom += d,
            _ => b.lateral += d,
        }
    }
    b.depth = if all != 0.0 {
        (y_top - all_y / all) / d_mean
    } else {
        f64::NAN
    };
    b
}

/// The windows of a run's reference and the reference positions they are measured on.
pub(super) struct Windows {
    pub list: Vec<Window>,
    /// The box as window 0 (every sphere; its volume is the box's).
    pub whole: Window,
    /// Number-mean diameter D̄ (m) and the section A (m²) of the reference.
    pub d_mean: f64,
    pub area: f64,
}

impl Windows {
    pub(super) fn new(state: &DemState, cells: &[f64]) -> Self {
        let r = &state.spheres.radius;
        let d_mean = 2.0 * r.iter().sum::<f64>() / r.len().max(1) as f64;
        Windows {
            list: WINDOW_DEPTHS
                .iter()
                .map(|&k| Window::new(state, cells, d_mean, k))
                .collect(),
            whole: Window {
                k: 0,
                y_lo: state.walls[BOTTOM].pos,
                y_hi: state.walls[TOP].pos,
                volume: state.box_volume(),
                member: vec![true; state.spheres.len()],
            },
            d_mean,
            area: state.wall_area(TOP),
        }
    }

    /// The windows' records and the budget of a step (`r0`: the reference state).
    pub(super) fn step(
        &self,
        r0: &DemState,
        resp: &Response,
        load: &StepLoad,
    ) -> (Vec<WindowStep>, LoadBudget) {
        let y_ref = &r0.spheres.pos;
        let list = self
            .list
            .iter()
            .map(|w| measure(w, resp, load, y_ref, w.volume / self.area))
            .collect();
        let mut b = budget(resp, load, r0.walls[TOP].pos, self.d_mean);
        let h0 = r0.walls[TOP].pos - r0.walls[BOTTOM].pos;
        let whole = measure(&self.whole, resp, load, y_ref, h0);
        b.phi = whole.phi;
        b.lever = whole.lever;
        (list, b)
    }
}

/// Window moduli from a probe response (E_k = −Δσ^c_k/ε_k, compression positive).
pub(super) fn moduli(r: &Reference, probe: &Response) -> Vec<f64> {
    let y_ref = &r.state.spheres.pos;
    r.windows
        .list
        .iter()
        .map(|w| {
            let dsig = probe.moment(w) / w.volume;
            -dsig / probe.strain(w, y_ref)
        })
        .collect()
}
