//! Plain CSV dumps of pores and throats, written to any `io::Write` (the caller opens files).

use super::{PoreNetwork, NO_THROAT};
use std::io::{self, Write};

/// One line per pore: id, 4 vertex ids, 4 throat ids (−1 on the hull), class, wall mask,
/// total and void volume, power centre, barycentre.
pub fn write_pores<W: Write>(net: &PoreNetwork, mut w: W) -> io::Result<()> {
    writeln!(
        w,
        "pore,v0,v1,v2,v3,t0,t1,t2,t3,class,walls,total_volume,void_volume,cx,cy,cz,bx,by,bz"
    )?;
    for p in 0..net.n_pores() {
        let v = net.pore_vertices[p];
        let t = net.pore_throats[p].map(|t| if t == NO_THROAT { -1 } else { t as i64 });
        let c = net.pore_center[p];
        let b = net.pore_barycenter[p];
        writeln!(
            w,
            "{p},{},{},{},{},{},{},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            v[0],
            v[1],
            v[2],
            v[3],
            t[0],
            t[1],
            t[2],
            t[3],
            net.pore_class[p] as u8,
            net.pore_walls[p],
            net.pore_total_volume[p],
            net.pore_volume[p],
            c[0],
            c[1],
            c[2],
            b[0],
            b[1],
            b[2]
        )?;
    }
    Ok(())
}

/// One line per throat: id, 2 pores, 3 vertices, wall mask, area, void area, sector areas,
/// solid lengths, entry radius, inscribed radius, entry pressure.
pub fn write_throats<W: Write>(net: &PoreNetwork, mut w: W) -> io::Result<()> {
    writeln!(
        w,
        "throat,pore0,pore1,v0,v1,v2,walls,area,void_area,sector0,sector1,sector2,solid0,solid1,solid2,entry_radius,inscribed_radius,entry_pressure"
    )?;
    for t in 0..net.n_throats() {
        let p = net.throat_pores[t];
        let v = net.throat_vertices[t];
        let s = net.throat_sector_area[t];
        let l = net.throat_solid_length[t];
        writeln!(
            w,
            "{t},{},{},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            p[0],
            p[1],
            v[0],
            v[1],
            v[2],
            net.throat_walls[t],
            net.throat_area[t],
            net.throat_void_area[t],
            s[0],
            s[1],
            s[2],
            l[0],
            l[1],
            l[2],
            net.throat_entry_radius[t],
            net.throat_inscribed_radius[t],
            net.throat_entry_pressure[t]
        )?;
    }
    Ok(())
}
