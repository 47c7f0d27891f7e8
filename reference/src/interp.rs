//! Attribute plane equations, built and evaluated with llvmpipe's exact float arithmetic
//! (`lp_state_setup.c`: `init_args`, `calc_coef4`; `lp_bld_interp.c`).

/// A plane equation `a(x, y) = a0 + dadx * x + dady * y` in window pixels.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Plane {
    /// Value at the origin of the evaluation coordinates.
    pub a0: f32,
    /// Derivative along x.
    pub dadx: f32,
    /// Derivative along y.
    pub dady: f32,
}

impl Plane {
    /// Evaluates `fma(dady, y, fma(dadx, x, a0))`, as llvmpipe's fused `fmuladd` does
    /// on FMA hosts. Single-sample callers pass integer pixel coordinates; MSAA callers
    /// pass pixel + 0.5 (centre) or pixel + sample offset.
    #[inline(always)]
    pub fn eval(&self, x: f32, y: f32) -> f32 {
        self.dady.mul_add(y, self.dadx.mul_add(x, self.a0))
    }
}

/// Per-triangle factors shared by every attribute's plane equation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneSetup {
    dy20_ooa: f32,
    dy01_ooa: f32,
    dx20_ooa: f32,
    dx01_ooa: f32,
    x0c: f32,
    y0c: f32,
}

impl PlaneSetup {
    /// Builds the factors from the unsnapped window positions (in the vertex order the
    /// fixed-point setup chose): `ooa = 1 / (dx01 * dy20 - dy01 * dx20)` with separate
    /// f32 operations; `x0c = x0 - 0.5` single-sample, `x0` under MSAA.
    pub fn new(p0: [f32; 2], p1: [f32; 2], p2: [f32; 2], multisample: bool) -> PlaneSetup {
        let dx01 = p0[0] - p1[0];
        let dy01 = p0[1] - p1[1];
        let dx20 = p2[0] - p0[0];
        let dy20 = p2[1] - p0[1];
        let e = dx01 * dy20;
        let f = dy01 * dx20;
        let ooa = 1.0 / (e - f);
        let offset = if multisample { 0.0 } else { 0.5 };
        PlaneSetup {
            dy20_ooa: dy20 * ooa,
            dy01_ooa: dy01 * ooa,
            dx20_ooa: dx20 * ooa,
            dx01_ooa: dx01 * ooa,
            x0c: p0[0] - offset,
            y0c: p0[1] - offset,
        }
    }

    /// Plane of an attribute with vertex values `a0, a1, a2`:
    /// `dadx = da01 * dy20_ooa - da20 * dy01_ooa`, `dady = da20 * dx01_ooa - da01 * dx20_ooa`,
    /// `a0' = a0 - (dadx * x0c + dady * y0c)`, all separate f32 operations.
    #[inline]
    pub fn plane(&self, a0: f32, a1: f32, a2: f32) -> Plane {
        let da01 = a0 - a1;
        let da20 = a2 - a0;
        let dadx = da01 * self.dy20_ooa - da20 * self.dy01_ooa;
        let dady = da20 * self.dx01_ooa - da01 * self.dx20_ooa;
        let origin = dadx * self.x0c + dady * self.y0c;
        Plane {
            a0: a0 - origin,
            dadx,
            dady,
        }
    }
}
