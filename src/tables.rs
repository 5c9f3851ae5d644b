//! Gridded N-D tables with multilinear interpolation.
//!
//! The data model follows DAVE-ML (AIAA S-119): a [`Breakpoints`] set is a named,
//! strictly increasing list of values that any number of tables may share (DAVE-ML
//! `breakpointDef`), and a [`GriddedTable`] holds one value per grid point, stored
//! with the **last** axis varying fastest (DAVE-ML `griddedTableDef`).
//!
//! Everything is validated when a table is built; after that a look-up cannot fail and
//! allocates nothing. Inputs outside the breakpoint range are **clamped** to the end
//! points (no extrapolation, as DAVE-ML `extrapolate="neither"` and JSBSim's
//! `FGTable::GetValue`). A NaN input gives a NaN result, which the step's non-finite
//! check then reports: a table never hides bad state.

use std::sync::Arc;

/// The largest number of dimensions a [`GriddedTable`] supports.
pub const MAX_DIMS: usize = 8;

/// Problems found while building a table or a breakpoint set.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// A breakpoint set has no values.
    #[error("breakpoints `{name}`: the list is empty")]
    EmptyBreakpoints {
        /// Name of the breakpoint set.
        name: String,
    },
    /// A breakpoint value is NaN or infinite.
    #[error("breakpoints `{name}`: value #{index} is not finite ({value})")]
    NonFiniteBreakpoint {
        /// Name of the breakpoint set.
        name: String,
        /// Zero-based position of the value.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// Breakpoints are not strictly increasing.
    #[error(
        "breakpoints `{name}`: not strictly increasing at value #{index} ({prev} is followed by {next})"
    )]
    NonMonotonicBreakpoints {
        /// Name of the breakpoint set.
        name: String,
        /// Zero-based position of the value that is not greater than its predecessor.
        index: usize,
        /// The value before it.
        prev: f64,
        /// The value itself.
        next: f64,
    },
    /// The table has no axes.
    #[error("table `{table}`: it has no breakpoint axes")]
    NoAxes {
        /// Name of the table.
        table: String,
    },
    /// The table has more axes than [`MAX_DIMS`].
    #[error("table `{table}`: {dims} axes, at most {MAX_DIMS} are supported")]
    TooManyDims {
        /// Name of the table.
        table: String,
        /// Number of axes asked for.
        dims: usize,
    },
    /// The number of data values does not match the product of the axis lengths.
    #[error("table `{table}`: {found} data values, but its breakpoints ({shape}) need {expected}")]
    SizeMismatch {
        /// Name of the table.
        table: String,
        /// Number of values the breakpoints call for.
        expected: usize,
        /// Number of values given.
        found: usize,
        /// The axis lengths, as `"7 x 3"`.
        shape: String,
    },
    /// A data value is NaN or infinite.
    #[error("table `{table}`: data value #{index} is not finite ({value})")]
    NonFiniteData {
        /// Name of the table.
        table: String,
        /// Zero-based position of the value in the data list.
        index: usize,
        /// The offending value.
        value: f64,
    },
}

/// Breakpoint sets up to this long are located by counting, longer ones by binary search.
const SHORT_SET: usize = 32;

/// A named, strictly increasing list of breakpoints, shareable between tables.
#[derive(Debug, Clone, PartialEq)]
pub struct Breakpoints {
    name: String,
    values: Box<[f64]>,
    /// `(n − 1) / (last − first)` for an evenly spaced set (every interval within 1 % of
    /// the mean), whose interval [`Self::locate`] then computes instead of searching;
    /// 0 otherwise.
    inv_step: f64,
}

impl Breakpoints {
    /// Builds a breakpoint set, checking that it is non-empty, finite and strictly increasing.
    pub fn new(name: impl Into<String>, values: Vec<f64>) -> Result<Self, TableError> {
        let name = name.into();
        if values.is_empty() {
            return Err(TableError::EmptyBreakpoints { name });
        }
        for (index, &value) in values.iter().enumerate() {
            if !value.is_finite() {
                return Err(TableError::NonFiniteBreakpoint { name, index, value });
            }
            if index > 0 && value <= values[index - 1] {
                return Err(TableError::NonMonotonicBreakpoints {
                    name,
                    index,
                    prev: values[index - 1],
                    next: value,
                });
            }
        }
        let n = values.len();
        let inv_step = if n >= 3 {
            let mean = (values[n - 1] - values[0]) / (n - 1) as f64;
            let even = values
                .windows(2)
                .all(|w| ((w[1] - w[0]) - mean).abs() <= 0.01 * mean);
            if even { 1.0 / mean } else { 0.0 }
        } else {
            0.0
        };
        Ok(Self {
            name,
            values: values.into_boxed_slice(),
            inv_step,
        })
    }

    /// The set's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The breakpoint values.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Number of breakpoints.
    #[allow(clippy::len_without_is_empty)] // never empty by construction
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Finds the interval holding `x`: the index `i` of its lower breakpoint and the
    /// fraction `t` in `[0, 1]` of the way to breakpoint `i + 1`.
    ///
    /// Values below the first breakpoint give `(0, 0.0)` and values above the last give
    /// `(n - 2, 1.0)`: the table is clamped, never extrapolated. A single-point set gives
    /// `(0, 0.0)` for every finite `x`. NaN gives `(0, NaN)`, so the result is NaN.
    #[inline(always)]
    pub fn locate(&self, x: f64) -> (usize, f64) {
        let v = &self.values;
        let n = v.len();
        if n == 1 {
            return (0, if x.is_nan() { f64::NAN } else { 0.0 });
        }
        // NaN first, so that the comparisons below see numbers only.
        if x.is_nan() {
            return (0, f64::NAN);
        }
        if x <= v[0] {
            return (0, 0.0);
        }
        if x >= v[n - 1] {
            return (n - 2, 1.0);
        }
        // v[0] < x < v[n-1]: i is the number of inner breakpoints v[1..n-1] at or below
        // x. Short sets count them (branch-free, vectorised: no chain of dependent loads
        // as in a binary search); long ones search.
        let i = if self.inv_step > 0.0 {
            // Evenly spaced: the interval from the spacing, then corrected (by at most one
            // step, as the spacing is even to 1 %) to the one with v[i] <= x < v[i + 1].
            // x > v[0], so the guess is >= 0 (and the casts saturate anyway: a guess
            // past the end is clamped to the last interval).
            let mut i = (((x - v[0]) * self.inv_step) as i64 as usize).min(n - 2);
            // Both loops stop inside: v[0] < x < v[n - 1].
            while i > 0 && x < v[i] {
                i -= 1;
            }
            while i + 2 < n && x >= v[i + 1] {
                i += 1;
            }
            i
        } else if n <= SHORT_SET {
            v[1..n - 1]
                .iter()
                .map(|&b| usize::from(b <= x))
                .sum::<usize>()
        } else {
            v.partition_point(|&b| b <= x) - 1
        };
        (i, (x - v[i]) / (v[i + 1] - v[i]))
    }

    /// [`Self::locate`] starting from the interval it found last time (`hint`, updated):
    /// successive evaluations of a vehicle (the stages of a step, the next step) mostly
    /// fall in the same interval, which two comparisons confirm. The result does not
    /// depend on the hint: inside the set it is the unique `i` with
    /// `v[i] <= x < v[i + 1]`; anywhere else (the ends, NaN) [`Self::locate`] decides.
    #[inline]
    pub fn locate_hinted(&self, x: f64, hint: &mut u32) -> (usize, f64) {
        let v = &self.values;
        let i = *hint as usize;
        if i + 1 < v.len() {
            let (a, b) = (v[i], v[i + 1]);
            if a <= x && x < b {
                return (i, (x - a) / (b - a));
            }
        }
        self.locate_and_hint(x, hint)
    }

    /// The miss path of [`Self::locate_hinted`], kept out of line so the hit path stays
    /// small where it is inlined.
    #[inline(never)]
    fn locate_and_hint(&self, x: f64, hint: &mut u32) -> (usize, f64) {
        let r = self.locate(x);
        *hint = r.0 as u32;
        r
    }
}

/// Linear interpolation in the located cell `(i, t)` of 1-D data: the arithmetic of every
/// 1-D look-up here (the planned terms of [`crate::aero::coefficients`] too).
#[inline(always)]
pub(crate) fn cell1(d: &[f64], (i, t): (usize, f64)) -> f64 {
    if t == 0.0 {
        return d[i];
    }
    d[i] + t * (d[i + 1] - d[i])
}

/// Bilinear interpolation in the cell whose first corner is `d[k]`, with `steps` to the
/// next corner along each axis (0 along an axis of one breakpoint) and the fractions
/// `t`: the arithmetic of every 2-D look-up here.
#[inline(always)]
pub(crate) fn cell2(d: &[f64], k: usize, steps: [usize; 2], t: [f64; 2]) -> f64 {
    cell2_by(|i| d[i], k, steps, t)
}

/// [`cell2`] reading the data through `at` (the DAVE-ML program reads its pooled data
/// unchecked): one formula, so every bilinear look-up rounds the same way.
#[inline(always)]
pub(crate) fn cell2_by(
    at: impl Fn(usize) -> f64,
    k: usize,
    [inx, jn]: [usize; 2],
    [tx, ty]: [f64; 2],
) -> f64 {
    let a = at(k) + ty * (at(k + jn) - at(k));
    let b = at(k + inx) + ty * (at(k + inx + jn) - at(k + inx));
    a + tx * (b - a)
}

/// Trilinear interpolation, as [`cell2`]: the arithmetic of every 3-D look-up here.
#[inline(always)]
pub(crate) fn cell3(d: &[f64], k: usize, steps: [usize; 3], t: [f64; 3]) -> f64 {
    cell3_by(|i| d[i], k, steps, t)
}

/// [`cell3`] reading the data through `at`, as [`cell2_by`].
#[inline(always)]
pub(crate) fn cell3_by(
    at: impl Fn(usize) -> f64,
    k: usize,
    [ix, iy, iz]: [usize; 3],
    [tx, ty, tz]: [f64; 3],
) -> f64 {
    let lerp = |k: usize| at(k) + tz * (at(k + iz) - at(k));
    let a0 = lerp(k);
    let a1 = lerp(k + iy);
    let b0 = lerp(k + ix);
    let b1 = lerp(k + ix + iy);
    let a = a0 + ty * (a1 - a0);
    let b = b0 + ty * (b1 - b0);
    a + tx * (b - a)
}

/// A gridded table over 1 to [`MAX_DIMS`] shared breakpoint axes, last axis fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct GriddedTable {
    name: String,
    axes: Vec<Arc<Breakpoints>>,
    /// Stride of each axis in `data` (the last axis has stride 1).
    strides: Vec<usize>,
    /// The step in `data` from a corner of a cell to the next corner along each axis: the
    /// axis's stride, or 0 for an axis of one breakpoint (unused past the last axis).
    steps: [usize; MAX_DIMS],
    /// Shared between clones: aircraft of one model read one copy (it stays in cache).
    data: Arc<[f64]>,
}

impl GriddedTable {
    /// Builds a table, checking that the data count matches the axes and every value is finite.
    pub fn new(
        name: impl Into<String>,
        axes: Vec<Arc<Breakpoints>>,
        data: Vec<f64>,
    ) -> Result<Self, TableError> {
        let name = name.into();
        if axes.is_empty() {
            return Err(TableError::NoAxes { table: name });
        }
        if axes.len() > MAX_DIMS {
            return Err(TableError::TooManyDims {
                table: name,
                dims: axes.len(),
            });
        }
        let expected: usize = axes.iter().map(|a| a.len()).product();
        if data.len() != expected {
            let shape = axes
                .iter()
                .map(|a| a.len().to_string())
                .collect::<Vec<_>>()
                .join(" x ");
            return Err(TableError::SizeMismatch {
                table: name,
                expected,
                found: data.len(),
                shape,
            });
        }
        if let Some((index, &value)) = data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(TableError::NonFiniteData {
                table: name,
                index,
                value,
            });
        }
        let mut strides = vec![1usize; axes.len()];
        for k in (0..axes.len() - 1).rev() {
            strides[k] = strides[k + 1] * axes[k + 1].len();
        }
        let mut steps = [0; MAX_DIMS];
        for (k, step) in steps.iter_mut().enumerate().take(axes.len()) {
            *step = if axes[k].len() > 1 { strides[k] } else { 0 };
        }
        Ok(Self {
            name,
            axes,
            strides,
            steps,
            data: Arc::from(data),
        })
    }

    /// The table's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of axes.
    pub fn dims(&self) -> usize {
        self.axes.len()
    }

    /// The breakpoint axes, in order.
    pub fn axes(&self) -> &[Arc<Breakpoints>] {
        &self.axes
    }

    /// The data, last axis varying fastest.
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// The data, shared (a clone costs a reference count).
    pub(crate) fn shared_data(&self) -> Arc<[f64]> {
        self.data.clone()
    }

    /// The step in `data` from a corner of a cell to the next corner along each axis:
    /// the axis's stride, or 0 for an axis of one breakpoint (as the interpolations
    /// step).
    pub(crate) fn corner_steps(&self) -> [usize; MAX_DIMS] {
        self.steps
    }

    /// The strides of the axes in `data`.
    pub(crate) fn strides(&self) -> &[usize] {
        &self.strides
    }

    /// Multilinear interpolation at `x` (one value per axis, in axis order), clamped at
    /// the table edges. Allocates nothing.
    ///
    /// # Panics
    /// If `x.len()` differs from [`dims`](Self::dims): callers wire inputs to tables at
    /// load time, so a mismatch is a bug in the caller ("fdm internal bug").
    #[inline]
    pub fn lookup(&self, x: &[f64]) -> f64 {
        assert!(
            x.len() == self.axes.len(),
            "fdm internal bug: table `{}` has {} axes, looked up with {} inputs",
            self.name,
            self.axes.len(),
            x.len()
        );
        match x.len() {
            1 => self.lookup1(x[0]),
            2 => self.lookup2(x[0], x[1]),
            3 => self.lookup3(x[0], x[1], x[2]),
            n => self.lookup_n(x, n),
        }
    }

    /// Linear interpolation in a 1-D table.
    #[inline]
    pub fn lookup1(&self, x: f64) -> f64 {
        debug_assert_eq!(self.axes.len(), 1);
        self.interp1(self.axes[0].locate(x))
    }

    /// Bilinear interpolation in a 2-D table.
    #[inline]
    pub fn lookup2(&self, x: f64, y: f64) -> f64 {
        debug_assert_eq!(self.axes.len(), 2);
        self.interp2(self.axes[0].locate(x), self.axes[1].locate(y))
    }

    /// Trilinear interpolation in a 3-D table.
    #[inline]
    pub fn lookup3(&self, x: f64, y: f64, z: f64) -> f64 {
        debug_assert_eq!(self.axes.len(), 3);
        self.interp3(
            self.axes[0].locate(x),
            self.axes[1].locate(y),
            self.axes[2].locate(z),
        )
    }

    /// Interpolation at cells already located on the table's axes (one `(i, t)` per axis
    /// from [`Breakpoints::locate`] on that axis's breakpoints): lets a caller that
    /// feeds many tables from the same breakpoint sets locate each set once.
    ///
    /// # Panics
    /// If `cells.len()` differs from [`dims`](Self::dims) (a wiring bug).
    #[inline]
    pub fn interpolate(&self, cells: &[(usize, f64)]) -> f64 {
        assert!(
            cells.len() == self.axes.len(),
            "fdm internal bug: table `{}` has {} axes, interpolated with {} cells",
            self.name,
            self.axes.len(),
            cells.len()
        );
        match cells.len() {
            1 => self.interp1(cells[0]),
            2 => self.interp2(cells[0], cells[1]),
            3 => self.interp3(cells[0], cells[1], cells[2]),
            n => self.interp_n(cells, n),
        }
    }

    /// Interpolation at located cells of a table with this many axes (the caller knows
    /// the dimension; [`Self::interpolate`] checks it).
    #[inline]
    pub(crate) fn interp1(&self, cell: (usize, f64)) -> f64 {
        cell1(&self.data, cell)
    }

    /// Interpolation at located cells of a table with this many axes (the caller knows
    /// the dimension; [`Self::interpolate`] checks it).
    #[inline]
    pub(crate) fn interp2(&self, (i, tx): (usize, f64), (j, ty): (usize, f64)) -> f64 {
        let st = &self.steps;
        cell2(
            &self.data,
            i * self.strides[0] + j,
            [st[0], st[1]],
            [tx, ty],
        )
    }

    /// Interpolation at located cells of a table with this many axes (the caller knows
    /// the dimension; [`Self::interpolate`] checks it).
    #[inline]
    pub(crate) fn interp3(
        &self,
        (i, tx): (usize, f64),
        (j, ty): (usize, f64),
        (l, tz): (usize, f64),
    ) -> f64 {
        let st = &self.steps;
        let k = i * self.strides[0] + j * self.strides[1] + l;
        cell3(&self.data, k, [st[0], st[1], st[2]], [tx, ty, tz])
    }

    /// General N-D interpolation over the 2^N corners of the cell holding `x`.
    fn lookup_n(&self, x: &[f64], n: usize) -> f64 {
        let mut cells = [(0usize, 0.0f64); MAX_DIMS];
        for k in 0..n {
            cells[k] = self.axes[k].locate(x[k]);
        }
        self.interp_n(&cells[..n], n)
    }

    /// N-D interpolation over the 2^N corners of located cells.
    fn interp_n(&self, cells: &[(usize, f64)], n: usize) -> f64 {
        let mut base = 0usize;
        let mut frac = [0.0f64; MAX_DIMS];
        let step = &self.steps;
        for k in 0..n {
            let (i, t) = cells[k];
            base += i * self.strides[k];
            frac[k] = t;
        }
        let mut sum = 0.0;
        for corner in 0..(1usize << n) {
            let mut w = 1.0;
            let mut idx = base;
            for k in 0..n {
                if corner & (1 << k) != 0 {
                    w *= frac[k];
                    idx += step[k];
                } else {
                    w *= 1.0 - frac[k];
                }
            }
            if w != 0.0 {
                sum += w * self.data[idx];
            }
        }
        // A NaN fraction gives w = NaN: make sure it reaches the result.
        if frac[..n].iter().any(|f| f.is_nan()) {
            return f64::NAN;
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counting (short sets) and binary search (long sets) find the same interval, at
    /// breakpoints, next to them and between them, on uneven sets either side of
    /// [`SHORT_SET`].
    #[test]
    fn locate_counts_and_searches_alike() {
        let uneven = |n: usize| -> Vec<f64> {
            (0..n)
                .map(|i| (i as f64).powi(2) * 0.37 - 5.0 + (i % 3) as f64 * 0.01)
                .collect()
        };
        // Evenly spaced sets (computed intervals), some only to within the 1 % allowed.
        let even = |n: usize| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    -0.35
                        + i as f64 * 0.0605
                        + if n % 2 == 0 {
                            0.0
                        } else {
                            (i % 2) as f64 * 3e-4
                        }
                })
                .collect()
        };
        let sets = [2, 3, 7, SHORT_SET - 1, SHORT_SET, SHORT_SET + 1, 200]
            .into_iter()
            .flat_map(|n| [(uneven(n), false), (even(n), n >= 3)]);
        for (v, computed) in sets {
            let n = v.len();
            let b = Breakpoints::new("x", v.clone()).unwrap();
            assert_eq!(b.inv_step > 0.0, computed, "set of {n}");
            let reference = |x: f64| -> (usize, f64) {
                if x <= v[0] {
                    return (0, 0.0);
                }
                if x >= v[n - 1] {
                    return (n - 2, 1.0);
                }
                let i = v.partition_point(|&q| q <= x) - 1;
                (i, (x - v[i]) / (v[i + 1] - v[i]))
            };
            let mut xs: Vec<f64> = v.clone();
            xs.extend(v.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            xs.extend(v.iter().map(|x| x.next_up()));
            xs.extend(v.iter().map(|x| x.next_down()));
            xs.extend([v[0] - 1.0, v[n - 1] + 1.0, f64::INFINITY, f64::NEG_INFINITY]);
            for &x in &xs {
                assert_eq!(b.locate(x), reference(x), "x = {x} in a set of {n}");
            }
            assert!(b.locate(f64::NAN).1.is_nan());
            // From every hint, the hinted search finds what the plain one finds.
            for x in xs.iter().copied().chain([f64::NAN]) {
                for h in 0..n as u32 + 1 {
                    let mut hint = h;
                    let (i, t) = b.locate_hinted(x, &mut hint);
                    let (ri, rt) = b.locate(x);
                    assert_eq!(i, ri, "x = {x}, hint {h}, set of {n}");
                    assert_eq!(t.to_bits(), rt.to_bits(), "x = {x}, hint {h}, set of {n}");
                }
            }
        }
    }

    fn bp(name: &str, v: &[f64]) -> Arc<Breakpoints> {
        Arc::new(Breakpoints::new(name, v.to_vec()).unwrap())
    }

    #[test]
    fn breakpoints_are_validated() {
        assert!(matches!(
            Breakpoints::new("a", vec![]),
            Err(TableError::EmptyBreakpoints { .. })
        ));
        let e = Breakpoints::new("alpha", vec![0.0, 1.0, 1.0]).unwrap_err();
        assert_eq!(
            e,
            TableError::NonMonotonicBreakpoints {
                name: "alpha".into(),
                index: 2,
                prev: 1.0,
                next: 1.0
            }
        );
        assert!(e.to_string().contains("alpha"));
        assert!(matches!(
            Breakpoints::new("a", vec![0.0, f64::NAN]),
            Err(TableError::NonFiniteBreakpoint { index: 1, .. })
        ));
    }

    #[test]
    fn table_size_and_values_are_validated() {
        let a = bp("a", &[0.0, 1.0, 2.0]);
        let b = bp("b", &[0.0, 1.0]);
        let e = GriddedTable::new("t", vec![a.clone(), b.clone()], vec![0.0; 5]).unwrap_err();
        assert!(matches!(
            e,
            TableError::SizeMismatch {
                expected: 6,
                found: 5,
                ..
            }
        ));
        assert!(e.to_string().contains("3 x 2"));
        let mut d = vec![0.0; 6];
        d[4] = f64::INFINITY;
        assert!(matches!(
            GriddedTable::new("t", vec![a, b], d),
            Err(TableError::NonFiniteData { index: 4, .. })
        ));
    }

    #[test]
    fn one_d_interpolates_and_clamps() {
        let t =
            GriddedTable::new("t", vec![bp("x", &[0.0, 1.0, 3.0])], vec![10.0, 20.0, 0.0]).unwrap();
        assert_eq!(t.lookup(&[0.5]), 15.0);
        assert_eq!(t.lookup(&[2.0]), 10.0);
        assert_eq!(t.lookup(&[-5.0]), 10.0);
        assert_eq!(t.lookup(&[99.0]), 0.0);
        assert_eq!(t.lookup(&[3.0]), 0.0);
        assert!(t.lookup(&[f64::NAN]).is_nan());
    }

    /// A multilinear function is reproduced exactly by multilinear interpolation, so the
    /// 2-D, 3-D and N-D paths can be checked against the function itself.
    fn f(x: &[f64]) -> f64 {
        let mut s = 1.5;
        for (k, &v) in x.iter().enumerate() {
            s += (k as f64 + 1.0) * v;
        }
        s + 0.25 * x.iter().product::<f64>()
    }

    fn grid(axes: &[Arc<Breakpoints>]) -> Vec<f64> {
        // Last axis fastest.
        let n: usize = axes.iter().map(|a| a.len()).product();
        let mut out = Vec::with_capacity(n);
        for flat in 0..n {
            let mut rem = flat;
            let mut x = vec![0.0; axes.len()];
            for k in (0..axes.len()).rev() {
                let len = axes[k].len();
                x[k] = axes[k].values()[rem % len];
                rem /= len;
            }
            out.push(f(&x));
        }
        out
    }

    #[test]
    fn n_d_paths_reproduce_multilinear_functions() {
        let all = [
            bp("a", &[-2.0, 0.0, 1.0, 4.0]),
            bp("b", &[0.0, 0.5, 2.0]),
            bp("c", &[-1.0, 1.0]),
            bp("d", &[0.0, 1.0, 2.0, 3.0, 10.0]),
        ];
        let pts = [
            [-1.0, 0.2, 0.3, 2.5],
            [3.9, 1.9, -0.99, 0.0],
            [0.0, 0.5, 1.0, 7.0],
        ];
        for dims in 1..=4 {
            let axes = all[..dims].to_vec();
            let t = GriddedTable::new("t", axes.clone(), grid(&axes)).unwrap();
            for p in &pts {
                let want = f(&p[..dims]);
                let got = t.lookup(&p[..dims]);
                assert!((got - want).abs() < 1e-12, "dims {dims}: {got} vs {want}");
                assert!((t.lookup_n(&p[..dims], dims) - want).abs() < 1e-12);
                let cells: Vec<(usize, f64)> =
                    (0..dims).map(|k| t.axes()[k].locate(p[k])).collect();
                assert!((t.interpolate(&cells) - want).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn clamping_in_every_dimension() {
        let axes = vec![
            bp("a", &[0.0, 1.0]),
            bp("b", &[0.0, 1.0]),
            bp("c", &[0.0, 1.0]),
        ];
        let t = GriddedTable::new("t", axes.clone(), grid(&axes)).unwrap();
        assert!((t.lookup(&[5.0, -5.0, 0.5]) - f(&[1.0, 0.0, 0.5])).abs() < 1e-12);
    }

    #[test]
    fn single_point_axes_act_as_constants() {
        let axes = vec![bp("a", &[2.0]), bp("b", &[0.0, 1.0])];
        let t = GriddedTable::new("t", axes, vec![3.0, 5.0]).unwrap();
        assert_eq!(t.lookup(&[-1.0, 0.5]), 4.0);
        assert_eq!(t.lookup_n(&[7.0, 0.5], 2), 4.0);
    }
}
