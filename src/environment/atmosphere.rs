//! The U.S. Standard Atmosphere, 1976, from -5 km to 86 km geometric altitude.
//!
//! Source: NOAA/NASA/USAF, *U.S. Standard Atmosphere, 1976*, NOAA-S/T 76-1562: the seven
//! geopotential layers of molecular-scale temperature to 84.852 km (86 km geometric),
//! the hydrostatic pressure equations (33a/33b), density from the perfect-gas law with the
//! sea-level molecular weight, the molecular-weight ratio table between 80 and 86 km for
//! kinetic temperature, speed of sound (eq. 50) and Sutherland's viscosity law (eq. 51).
//! Altitudes above 86 km are clamped to 86 km and below -5 km to -5 km (documented edges).

/// Universal gas constant used by the standard, J/(kmol·K).
pub const R_STAR: f64 = 8_314.32;
/// Sea-level mean molecular weight, kg/kmol.
pub const M0: f64 = 28.964_4;
/// Specific gas constant of air, J/(kg·K).
pub const R_AIR: f64 = R_STAR / M0;
/// Ratio of specific heats.
pub const GAMMA: f64 = 1.4;
/// Standard gravity for geopotential, m/s².
pub const G0: f64 = 9.806_65;
/// Effective earth radius for geopotential altitude, m.
pub const R0_M: f64 = 6_356_766.0;
/// Sea-level temperature, K.
pub const T0_K: f64 = 288.15;
/// Sea-level pressure, Pa.
pub const P0_PA: f64 = 101_325.0;
/// Sutherland's constant beta, kg/(s·m·K^½).
pub const SUTHERLAND_BETA: f64 = 1.458e-6;
/// Sutherland's constant S, K.
pub const SUTHERLAND_S_K: f64 = 110.4;
/// Highest geometric altitude modelled, m.
pub const MAX_ALT_M: f64 = 86_000.0;
/// Lowest geometric altitude modelled, m.
pub const MIN_ALT_M: f64 = -5_000.0;

/// Layer bases (geopotential m) and molecular-scale temperature gradients (K/m).
const LAYER_H_M: [f64; 8] = [
    0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0, 84_852.0,
];
const LAYER_LAPSE_K_PER_M: [f64; 7] = [-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002];

/// Ratio M/M0 of the standard's Table 8 from 80 km to 86 km geometric, every 500 m.
const MW_RATIO: [f64; 13] = [
    1.000_000, 0.999_996, 0.999_989, 0.999_971, 0.999_941, 0.999_909, 0.999_870, 0.999_829,
    0.999_786, 0.999_741, 0.999_694, 0.999_641, 0.999_579,
];

/// The thermodynamic state of the air at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirState {
    /// Kinetic temperature, K.
    pub temperature_k: f64,
    /// Static pressure, Pa.
    pub pressure_pa: f64,
    /// Density, kg/m³.
    pub density_kgm3: f64,
    /// Speed of sound, m/s.
    pub speed_of_sound_mps: f64,
    /// Dynamic viscosity, Pa·s.
    pub viscosity_pas: f64,
}

/// The US 1976 atmosphere with an optional sea-level temperature offset (an "ISA+ΔT" day)
/// and a sea-level pressure different from standard.
///
/// With offsets, the temperature profile is shifted by `temperature_offset_k` at every
/// altitude and pressure is scaled by `sea_level_pressure_pa / 101 325` (the hydrostatic
/// profile of the standard day, kept so that pressure altitude stays consistent);
/// density follows from the perfect-gas law. With both offsets zero this is exactly the
/// standard.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Us1976 {
    /// Temperature offset from standard at every altitude, K.
    pub temperature_offset_k: f64,
    /// Sea-level pressure, Pa (standard: 101 325).
    pub sea_level_pressure_pa: f64,
    base_t_k: [f64; 8],
    base_p_pa: [f64; 8],
}

impl Default for Us1976 {
    fn default() -> Self {
        Self::standard()
    }
}

impl Us1976 {
    /// The standard day.
    pub fn standard() -> Self {
        Self::with_offsets(0.0, P0_PA)
    }

    /// A non-standard day (see the type docs).
    pub fn with_offsets(temperature_offset_k: f64, sea_level_pressure_pa: f64) -> Self {
        // Base temperature and pressure of each layer, from the sea-level values.
        let (mut t, mut p) = ([0.0; 8], [0.0; 8]);
        t[0] = T0_K;
        p[0] = P0_PA;
        for i in 0..7 {
            let dh = LAYER_H_M[i + 1] - LAYER_H_M[i];
            let l = LAYER_LAPSE_K_PER_M[i];
            t[i + 1] = t[i] + l * dh;
            p[i + 1] = if l == 0.0 {
                p[i] * (-G0 * M0 * dh / (R_STAR * t[i])).exp()
            } else {
                p[i] * (t[i] / t[i + 1]).powf(G0 * M0 / (R_STAR * l))
            };
        }
        Self {
            temperature_offset_k,
            sea_level_pressure_pa,
            base_t_k: t,
            base_p_pa: p,
        }
    }

    /// Geopotential altitude (m') of a geometric altitude (m).
    #[inline]
    pub fn geopotential_m(alt_geometric_m: f64) -> f64 {
        R0_M * alt_geometric_m / (R0_M + alt_geometric_m)
    }

    /// The air at a geometric altitude above mean sea level.
    #[inline]
    pub fn at_geometric(&self, alt_m: f64) -> AirState {
        let (tm, p_std) = self.standard_day(alt_m);
        self.state(alt_m.clamp(MIN_ALT_M, MAX_ALT_M), tm, p_std)
    }

    /// [`Self::at_geometric`] inlined around an out-of-line standard day, so that the
    /// caller's compiler sees the fields it does not read (and leaves them out).
    #[inline(always)]
    pub fn at_geometric_inline(&self, alt_m: f64) -> AirState {
        let (tm, p_std) = self.standard_day_cold(alt_m);
        self.state(alt_m.clamp(MIN_ALT_M, MAX_ALT_M), tm, p_std)
    }

    /// The standard day's molecular-scale temperature (K) and pressure (Pa) at a
    /// geometric altitude (clamped to the modelled range).
    #[inline]
    fn standard_day(&self, alt_m: f64) -> (f64, f64) {
        let (_, h, i, tm) = self.locate(alt_m);
        let l = LAYER_LAPSE_K_PER_M[i];
        let tb = self.base_t_k[i];
        let dh = h - LAYER_H_M[i];
        let p_std = if l == 0.0 {
            self.base_p_pa[i] * (-G0 * M0 * dh / (R_STAR * tb)).exp()
        } else {
            // (tb/tm)^k as exp(k ln(tb/tm)): the same value to a few ulp, at about half
            // the cost of the general `powf`.
            self.base_p_pa[i] * ((G0 * M0 / (R_STAR * l)) * (tb / tm).ln()).exp()
        };
        (tm, p_std)
    }

    /// A geometric altitude's place in the standard: the altitude clamped to the modelled
    /// range, its geopotential altitude, its layer and the standard day's molecular-scale
    /// temperature there.
    #[inline(always)]
    fn locate(&self, alt_m: f64) -> (f64, f64, usize, f64) {
        let z = alt_m.clamp(MIN_ALT_M, MAX_ALT_M);
        let h = Self::geopotential_m(z);
        let i = layer_of(h);
        (
            z,
            h,
            i,
            self.base_t_k[i] + LAYER_LAPSE_K_PER_M[i] * (h - LAYER_H_M[i]),
        )
    }

    /// The air from the standard day's molecular-scale temperature and pressure at a
    /// geometric altitude: the day's offsets, kinetic temperature, density, speed of
    /// sound and viscosity.
    #[inline(always)]
    fn state(&self, z: f64, tm_std: f64, p_std: f64) -> AirState {
        let p = p_std * (self.sea_level_pressure_pa / P0_PA);
        let tm = tm_std + self.temperature_offset_k;
        // Kinetic temperature differs from molecular-scale temperature above 80 km.
        let t = if z > 80_000.0 {
            let x = (z - 80_000.0) / 500.0;
            let k = (x as usize).min(11);
            let f = x - k as f64;
            tm * (MW_RATIO[k] + f * (MW_RATIO[k + 1] - MW_RATIO[k]))
        } else {
            tm
        };
        AirState {
            temperature_k: t,
            pressure_pa: p,
            density_kgm3: p / (R_AIR * tm),
            speed_of_sound_mps: (GAMMA * R_AIR * tm).sqrt(),
            viscosity_pas: sutherland_viscosity_pas(t),
        }
    }

    /// [`Self::standard_day`] out of line: the anchored evaluation's fallback, kept out of
    /// the step's inlined code (and returning in registers, so that the two paths' air
    /// is assembled in one place).
    #[cold]
    #[inline(never)]
    fn standard_day_cold(&self, alt_m: f64) -> (f64, f64) {
        self.standard_day(alt_m)
    }

    /// The air at a geometric altitude, exactly, with what
    /// [`at_geometric_near`](Self::at_geometric_near) needs to evaluate altitudes near it.
    pub fn anchor(&self, alt_m: f64) -> AtmosphereAnchor {
        let (z, _, i, tm_std) = self.locate(alt_m);
        let l = LAYER_LAPSE_K_PER_M[i];
        let air = self.at_geometric(z);
        let p_std = air.pressure_pa / (self.sea_level_pressure_pa / P0_PA);
        // p/p0 = (1 + u)^α with u = L·Δh/Tm0 and α = -g0·M0/(R*·L) in a gradient layer,
        // e^u with u = -g0·M0·Δh/(R*·Tm0) in an isothermal one: both as the nested
        // series 1 + c1·u·(1 + c2·u·(1 + ...)).
        let du_dh = if l == 0.0 {
            -G0 * M0 / (R_STAR * tm_std)
        } else {
            l / tm_std
        };
        // The series' coefficients b_j of u^j: b_0 = 1, b_j = b_(j-1) · c_j with
        // c_j = 1/j (exponential) or (α - j + 1)/j (binomial).
        let alpha = -G0 * M0 / (R_STAR * l);
        let mut coef = [1.0; ANCHOR_DEGREE + 1];
        for j in 1..=ANCHOR_DEGREE {
            let jf = j as f64;
            let c = if l == 0.0 {
                1.0 / jf
            } else {
                (alpha - jf + 1.0) / jf
            };
            coef[j] = coef[j - 1] * c;
        }
        // Density, ρ/ρ_a = (p/p_a)·(Tm_a/Tm). In a gradient layer Tm = Tm_a·(1 + κ·u)
        // with κ = Tm_std,a / Tm_a (the day's offset is not scaled by the lapse), so the
        // density's series is the pressure's times Σ (-κ u)^j; in an isothermal layer it
        // is the pressure's. |κ·u| < 0.01 within ANCHOR_DZ_M in the gradient layers, so
        // the product's first neglected term is below 1e-16 of the value.
        let tm_a = tm_std + self.temperature_offset_k;
        let kappa = if l == 0.0 { 0.0 } else { tm_std / tm_a };
        let mut density_coef = [0.0; ANCHOR_DEGREE + 1];
        for (j, d) in density_coef.iter_mut().enumerate() {
            let mut neg_kappa_k = 1.0;
            for k in 0..=j {
                *d += coef[j - k] * neg_kappa_k;
                neg_kappa_k *= -kappa;
            }
        }
        // u from the geometric offset dz, without the geopotential altitude's division:
        // h - h_a = R0²·dz / ((R0 + z)(R0 + z_a)) = (R0 / (R0 + z_a))²·dz / (1 + ε) with
        // ε = dz / (R0 + z_a), |ε| < 4e-5: to ε³ (the next term is below 3e-18).
        let inv_r = 1.0 / (R0_M + z);
        let du_dz = du_dh * (R0_M * inv_r) * (R0_M * inv_r);
        // The layer's edges as geometric altitudes (z = R0·h / (R0 - h)).
        let z_of = |h: f64| R0_M * h / (R0_M - h);
        // Served: the same layer, within ANCHOR_DZ_M, below the molecular-weight
        // region and inside the modelled range (no clamping).
        let serves = (MIN_ALT_M..=80_000.0).contains(&alt_m);
        AtmosphereAnchor {
            alt_m,
            air,
            z_lo_m: if i == 0 {
                f64::NEG_INFINITY
            } else {
                z_of(LAYER_H_M[i])
            },
            z_hi_m: if i == 6 {
                f64::INFINITY
            } else {
                z_of(LAYER_H_M[i + 1])
            },
            tm_std_k: tm_std,
            dtm_du_k: if l == 0.0 { 0.0 } else { tm_std },
            p_std_pa: p_std,
            du_dz,
            inv_r_m: inv_r,
            coef,
            density_coef,
            max_dz_m: if serves { ANCHOR_DZ_M } else { -1.0 },
            temperature_offset_k: self.temperature_offset_k,
            sea_level_pressure_pa: self.sea_level_pressure_pa,
        }
    }

    /// The air at a geometric altitude near an [`anchor`](Self::anchor) made by this
    /// atmosphere: the same state as [`at_geometric`](Self::at_geometric) (within 1e-14
    /// relative, its own rounding: see the tests) without its logarithm and exponential.
    /// The pressure and the density are carried from the anchor by their series, which
    /// converge to rounding within [`ANCHOR_DZ_M`] in every layer, with no division (the
    /// geopotential altitude's offset is a series in the geometric one too). Falls back to the exact evaluation farther away,
    /// in another layer, above 80 km, or for an anchor of another day.
    #[inline(always)]
    pub fn at_geometric_near(&self, alt_m: f64, a: &AtmosphereAnchor) -> AirState {
        let dz = alt_m - a.alt_m;
        if !(dz.abs() <= a.max_dz_m
            && alt_m >= a.z_lo_m
            && alt_m < a.z_hi_m
            && self.temperature_offset_k == a.temperature_offset_k
            && self.sea_level_pressure_pa == a.sea_level_pressure_pa
            && (MIN_ALT_M..=80_000.0).contains(&alt_m))
        {
            return self.at_geometric_inline(alt_m);
        }
        let eps = dz * a.inv_r_m;
        let u = a.du_dz * dz * (1.0 - eps * (1.0 - eps * (1.0 - eps)));
        let tm_std = a.tm_std_k + a.dtm_du_k * u;
        // Estrin's scheme: each degree-8 polynomial in four levels of multiply-adds
        // instead of eight dependent ones; the two share the powers of u.
        let (u2, u4) = (u * u, u * u * (u * u));
        let estrin = |b: &[f64; ANCHOR_DEGREE + 1]| {
            let low = (b[0] + b[1] * u) + (b[2] + b[3] * u) * u2;
            let high = (b[4] + b[5] * u) + (b[6] + b[7] * u) * u2;
            low + (high + b[8] * u4) * u4
        };
        let p_std = a.p_std_pa * estrin(&a.coef);
        let density = a.air.density_kgm3 * estrin(&a.density_coef);
        let mut air = self.state(alt_m, tm_std, p_std);
        air.density_kgm3 = density;
        air
    }
}

/// Degree of the anchored pressure series. Within [`ANCHOR_DZ_M`] |α·u| and |u| stay
/// below 0.04 in every layer, so the first neglected term is below (0.04)⁹/9! ≈ 7e-19 of
/// the value.
const ANCHOR_DEGREE: usize = 8;
/// How far from its anchor an altitude is carried by the series, m.
pub const ANCHOR_DZ_M: f64 = 250.0;

/// The layer (0..=6) of a geopotential altitude.
#[inline(always)]
fn layer_of(h: f64) -> usize {
    let mut i = 0;
    while i < 6 && h >= LAYER_H_M[i + 1] {
        i += 1;
    }
    i
}

/// Sutherland's law (the standard's eq. 51): dynamic viscosity at a kinetic temperature.
#[inline]
pub fn sutherland_viscosity_pas(t_k: f64) -> f64 {
    SUTHERLAND_BETA * t_k * t_k.sqrt() / (t_k + SUTHERLAND_S_K)
}

/// The atmosphere evaluated exactly at one altitude, with the coefficients that carry
/// its pressure to nearby altitudes ([`Us1976::anchor`], [`Us1976::at_geometric_near`]).
/// The integrator keeps one per vehicle, beside its [`crate::earth::GeodeticAnchor`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtmosphereAnchor {
    /// Geometric altitude of the anchor, m.
    pub alt_m: f64,
    /// The air there.
    pub air: AirState,
    /// The layer's edges, geometric altitude, m.
    z_lo_m: f64,
    z_hi_m: f64,
    /// The standard day's molecular-scale temperature at the anchor and its rate in u, K.
    tm_std_k: f64,
    dtm_du_k: f64,
    p_std_pa: f64,
    /// u per metre of geometric altitude at the anchor, and 1 / (R0 + z_a).
    du_dz: f64,
    inv_r_m: f64,
    /// The pressure's and the density's series in u.
    coef: [f64; ANCHOR_DEGREE + 1],
    density_coef: [f64; ANCHOR_DEGREE + 1],
    max_dz_m: f64,
    temperature_offset_k: f64,
    sea_level_pressure_pa: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tabulated values of the standard (NOAA-S/T 76-1562, Tables I-III) at the layer
    /// boundaries, by geometric altitude: (Z m, T K, p Pa, rho kg/m³, a m/s).
    const TABLE: [(f64, f64, f64, f64, f64); 8] = [
        (0.0, 288.150, 1.013_25e5, 1.2250, 340.294),
        (11_019.0, 216.650, 2.263_2e4, 3.639_2e-1, 295.070),
        (20_063.0, 216.650, 5.474_9e3, 8.803_5e-2, 295.070),
        (32_162.0, 228.650, 8.680_2e2, 1.322_5e-2, 303.131),
        (47_350.0, 270.650, 1.109_1e2, 1.427_5e-3, 329.799),
        (51_413.0, 270.650, 6.693_9e1, 8.616_0e-4, 329.799),
        (71_802.0, 214.650, 3.956_4e0, 6.421_1e-5, 293.704),
        (86_000.0, 186.87, 3.733_8e-1, 6.958e-6, 274.096),
    ];

    #[test]
    fn layer_boundaries_match_the_standard_tables() {
        let atm = Us1976::standard();
        for (z, t, p, rho, a) in TABLE {
            let s = atm.at_geometric(z);
            assert!(
                (s.temperature_k - t).abs() < 0.006,
                "T at {z}: {}",
                s.temperature_k
            );
            // Tables give 5 significant figures; allow the last digit's rounding.
            assert!(
                ((s.pressure_pa - p) / p).abs() < 1.2e-4,
                "p at {z}: {}",
                s.pressure_pa
            );
            assert!(
                ((s.density_kgm3 - rho) / rho).abs() < 2.5e-4,
                "rho at {z}: {}",
                s.density_kgm3
            );
            assert!(
                (s.speed_of_sound_mps - a).abs() < 0.002,
                "a at {z}: {}",
                s.speed_of_sound_mps
            );
        }
        let sl = atm.at_geometric(0.0);
        assert!((sl.viscosity_pas - 1.7894e-5).abs() < 1e-9);
    }

    #[test]
    fn nesc_reference_at_30000_ft() {
        // NESC case 1, t = 0, 30 000 ft, as sim_04/sim_05 give it (sim_01 uses another
        // temperature model): 411.838873082 °R, 629.67 lbf/ft² (the tools spread over
        // 629.667..629.680), 8.90686e-4 slug/ft³, 994.8495 ft/s.
        let s = Us1976::standard().at_geometric(30_000.0 * 0.3048);
        assert!((s.temperature_k / crate::units::K_PER_R - 411.838_873_082).abs() < 1e-8);
        assert!((s.pressure_pa / crate::units::PA_PER_PSF - 629.67).abs() < 0.01);
        assert!((s.density_kgm3 / crate::units::KGM3_PER_SLUGFT3 - 8.906_86e-4).abs() < 2e-10);
        assert!((s.speed_of_sound_mps / 0.3048 - 994.849_5).abs() < 1e-3);
    }

    #[test]
    fn continuous_across_layers_and_clamped_at_edges() {
        let atm = Us1976::standard();
        for hb in LAYER_H_M[1..7].iter() {
            let z = R0_M * hb / (R0_M - hb);
            let lo = atm.at_geometric(z - 1e-6);
            let hi = atm.at_geometric(z + 1e-6);
            assert!((lo.pressure_pa - hi.pressure_pa).abs() / lo.pressure_pa < 1e-9);
            assert!((lo.temperature_k - hi.temperature_k).abs() < 1e-6);
        }
        assert_eq!(atm.at_geometric(200_000.0), atm.at_geometric(86_000.0));
        assert_eq!(atm.at_geometric(-9_000.0), atm.at_geometric(-5_000.0));
    }

    #[test]
    fn offsets() {
        let hot = Us1976::with_offsets(15.0, 102_000.0).at_geometric(0.0);
        assert!((hot.temperature_k - 303.15).abs() < 1e-9);
        assert!((hot.pressure_pa - 102_000.0).abs() < 1e-9);
        assert!((hot.density_kgm3 - 102_000.0 / (R_AIR * 303.15)).abs() < 1e-12);
    }

    /// The anchored evaluation against the exact one in every layer, at every distance
    /// it serves, on a standard and a non-standard day.
    #[test]
    fn anchored_evaluation_matches_the_exact_one() {
        let mut worst: f64 = 0.0;
        for atm in [Us1976::standard(), Us1976::with_offsets(-20.0, 99_000.0)] {
            let mut z0 = -4_900.0;
            while z0 < 80_000.0 {
                let a = atm.anchor(z0);
                assert_eq!(a.air, atm.at_geometric(z0));
                for k in -50..=50 {
                    let z = z0 + ANCHOR_DZ_M * f64::from(k) / 50.0;
                    let near = atm.at_geometric_near(z, &a);
                    let exact = atm.at_geometric(z);
                    for (x, y) in [
                        (near.pressure_pa, exact.pressure_pa),
                        (near.density_kgm3, exact.density_kgm3),
                        (near.temperature_k, exact.temperature_k),
                        (near.speed_of_sound_mps, exact.speed_of_sound_mps),
                        (near.viscosity_pas, exact.viscosity_pas),
                    ] {
                        worst = worst.max(((x - y) / y).abs());
                    }
                }
                z0 += 317.0;
            }
            // An anchor of another day is not used.
            let other = Us1976::with_offsets(10.0, P0_PA).anchor(1000.0);
            assert_eq!(
                atm.at_geometric_near(1000.0, &other),
                atm.at_geometric(1000.0)
            );
        }
        // The exact evaluation itself is within 5.4e-15 of 40-digit arithmetic here
        // (exp(k·ln x) with k up to 34 in the 20-32 km layer). The anchored one, with
        // pressure and density each by its series, differs from it by up to 7.6e-15
        // (7.1e-15 when the density was the pressure's quotient).
        println!("worst relative difference {worst:e}");
        assert!(worst < 1e-14, "worst relative difference {worst}");
    }
}
