//! The hot path: a validated flat [`Program`] of [`Op`]s over a slice of value slots, its
//! breakpoint locators and its table-interpolation kernels.
//!
//! Slots are laid out `[variables | constants | temporaries]`; every operand is a slot
//! index fixed at load time. Evaluation is one pass over the ops (with forward jumps for
//! `piecewise`) up to the final [`Op::End`], touches no map or string, and allocates
//! nothing. Table functions are split in two steps: [`Locator`]s find the cell of each
//! input in its breakpoints once (shared between the functions that read the same input
//! through the same breakpoint set), and the `Lookup*` ops interpolate in those cells: one
//! op per run of tables of one dimension, made of [`Group`]s of tables of one shape read
//! through the same cells, with a kernel per dimension (1, 2, 3, and a general one
//! beyond).
//!
//! # Bounds
//!
//! [`ProgramBuilder::finish`] checks, once, every index the program will ever use: slot
//! operands against the slot count; jump targets (forward only) against the program
//! length, with `End` last and only there; cell, group, entry and kernel indices against
//! their tables; each locator's breakpoint range and ends; and each table's largest
//! possible data index (from the breakpoint counts of its axes) against the pooled table
//! data. It also checks that every `Locate` runs unconditionally (no jump skips one)
//! before the first look-up of its cell, and [`Locator::locate`] only ever produces a
//! cell index `i <= n - 2` (`0` for a single-point set), whatever the state's previous
//! cell (the hint) holds. [`Program::run`] asserts the slot and cell counts of the state
//! it is given, and then reads and writes without bounds checks. In debug builds every
//! such access is still checked with `debug_assert!`.
//!
//! # Results
//!
//! Every op computes exactly what the MathML operator it stands for computes, in the same
//! floating-point operations and order, so the results are bit for bit those of the plain
//! one-operator-per-op interpreter this replaced (kept in the test build as
//! `daveml::reference` and compared against). Fused ops only skip the store and reload
//! of a temporary: [`Op::MulAdd`] is the product rounded and then the sum (never a fused
//! multiply-add), `a + (-b)` becomes `a - b` (IEEE 754 defines subtraction that way), and
//! a relation used only as a `piecewise` condition becomes a conditional jump. The scalar
//! functions ([`unary`], [`binary`], [`nary`]) are shared with the load-time constant
//! folder, so a folded value is the value the op would have computed.

use std::sync::Arc;

use crate::tables::{Breakpoints, GriddedTable, MAX_DIMS};

use super::mathml::{BinOp, NaryOp, UnOp};

/// One instruction. `dst`, `a`, `b`, `c`, `cond`, `lo`, `hi` are slot indices; `target`
/// is an op index; `loc` is a locator (cell) index; `start`/`count` select table groups
/// and `k` a general kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[rustfmt::skip]
pub(crate) enum Op {
    Copy { dst: u32, a: u32 },
    Neg { dst: u32, a: u32 },
    Not { dst: u32, a: u32 },
    Abs { dst: u32, a: u32 },
    Sin { dst: u32, a: u32 },
    Cos { dst: u32, a: u32 },
    Tan { dst: u32, a: u32 },
    Asin { dst: u32, a: u32 },
    Acos { dst: u32, a: u32 },
    Atan { dst: u32, a: u32 },
    Exp { dst: u32, a: u32 },
    Ln { dst: u32, a: u32 },
    Log10 { dst: u32, a: u32 },
    Sqrt { dst: u32, a: u32 },
    Floor { dst: u32, a: u32 },
    Ceil { dst: u32, a: u32 },
    /// `Log`: log of `a` in base `b`; `Root`: `b`-th root of `a`; `Atan2`: atan2(a, b).
    Add { dst: u32, a: u32, b: u32 },
    Sub { dst: u32, a: u32, b: u32 },
    Mul { dst: u32, a: u32, b: u32 },
    Div { dst: u32, a: u32, b: u32 },
    Pow { dst: u32, a: u32, b: u32 },
    Atan2 { dst: u32, a: u32, b: u32 },
    Log { dst: u32, a: u32, b: u32 },
    Root { dst: u32, a: u32, b: u32 },
    Min { dst: u32, a: u32, b: u32 },
    Max { dst: u32, a: u32, b: u32 },
    Lt { dst: u32, a: u32, b: u32 },
    Gt { dst: u32, a: u32, b: u32 },
    Le { dst: u32, a: u32, b: u32 },
    Ge { dst: u32, a: u32, b: u32 },
    Eq { dst: u32, a: u32, b: u32 },
    Neq { dst: u32, a: u32, b: u32 },
    And { dst: u32, a: u32, b: u32 },
    Or { dst: u32, a: u32, b: u32 },
    Xor { dst: u32, a: u32, b: u32 },
    /// `s[a] * s[b] + s[c]`: the product rounded, then the sum (a `times` of two operands
    /// inside a `plus`), never a fused multiply-add.
    MulAdd { dst: u32, a: u32, b: u32, c: u32 },
    /// Limit `dst` to `[s[lo], s[hi]]`, NaN passing through.
    Clamp { dst: u32, lo: u32, hi: u32 },
    /// Jump to `target` unless `s[cond]` is true.
    JumpIfFalse { cond: u32, target: u32 },
    /// Jump to `target` unless `s[a] < s[b]` (a `piecewise` condition; NaN jumps).
    JumpUnlessLt { a: u32, b: u32, target: u32 },
    JumpUnlessGt { a: u32, b: u32, target: u32 },
    JumpUnlessLe { a: u32, b: u32, target: u32 },
    JumpUnlessGe { a: u32, b: u32, target: u32 },
    JumpUnlessEq { a: u32, b: u32, target: u32 },
    JumpUnlessNeq { a: u32, b: u32, target: u32 },
    Jump { target: u32 },
    /// Locate a function input in its breakpoints: cell `loc` from locator `loc`.
    Locate { loc: u32 },
    /// 1-D tables: groups `start..start + count` of [`Program`]'s table groups.
    Lookup1 { start: u32, count: u32 },
    /// 2-D tables: groups `start..start + count`.
    Lookup2 { start: u32, count: u32 },
    /// 3-D tables: groups `start..start + count`.
    Lookup3 { start: u32, count: u32 },
    /// A table of 4 or more dimensions: kernel `k` of the general kernels.
    LookupN { k: u32 },
    /// The end of the program: its last op, and only there.
    End,
}

impl Op {
    /// Applies `f` to every slot operand (not to jump targets, cells or kernel indices;
    /// the kernels' output slots are variables, never rewritten).
    pub(crate) fn map_slots(&mut self, mut f: impl FnMut(u32) -> u32) {
        use Op::*;
        match self {
            Copy { dst, a }
            | Neg { dst, a }
            | Not { dst, a }
            | Abs { dst, a }
            | Sin { dst, a }
            | Cos { dst, a }
            | Tan { dst, a }
            | Asin { dst, a }
            | Acos { dst, a }
            | Atan { dst, a }
            | Exp { dst, a }
            | Ln { dst, a }
            | Log10 { dst, a }
            | Sqrt { dst, a }
            | Floor { dst, a }
            | Ceil { dst, a } => {
                *dst = f(*dst);
                *a = f(*a);
            }
            Add { dst, a, b }
            | Sub { dst, a, b }
            | Mul { dst, a, b }
            | Div { dst, a, b }
            | Pow { dst, a, b }
            | Atan2 { dst, a, b }
            | Log { dst, a, b }
            | Root { dst, a, b }
            | Min { dst, a, b }
            | Max { dst, a, b }
            | Lt { dst, a, b }
            | Gt { dst, a, b }
            | Le { dst, a, b }
            | Ge { dst, a, b }
            | Eq { dst, a, b }
            | Neq { dst, a, b }
            | And { dst, a, b }
            | Or { dst, a, b }
            | Xor { dst, a, b }
            | Clamp { dst, lo: a, hi: b } => {
                *dst = f(*dst);
                *a = f(*a);
                *b = f(*b);
            }
            MulAdd { dst, a, b, c } => {
                *dst = f(*dst);
                *a = f(*a);
                *b = f(*b);
                *c = f(*c);
            }
            JumpIfFalse { cond, .. } => *cond = f(*cond),
            JumpUnlessLt { a, b, .. }
            | JumpUnlessGt { a, b, .. }
            | JumpUnlessLe { a, b, .. }
            | JumpUnlessGe { a, b, .. }
            | JumpUnlessEq { a, b, .. }
            | JumpUnlessNeq { a, b, .. } => {
                *a = f(*a);
                *b = f(*b);
            }
            Jump { .. }
            | Locate { .. }
            | Lookup1 { .. }
            | Lookup2 { .. }
            | Lookup3 { .. }
            | LookupN { .. }
            | End => {}
        }
    }

    /// The jump target, for the jumps.
    fn target(&self) -> Option<u32> {
        use Op::*;
        match *self {
            JumpIfFalse { target, .. }
            | JumpUnlessLt { target, .. }
            | JumpUnlessGt { target, .. }
            | JumpUnlessLe { target, .. }
            | JumpUnlessGe { target, .. }
            | JumpUnlessEq { target, .. }
            | JumpUnlessNeq { target, .. }
            | Jump { target } => Some(target),
            _ => None,
        }
    }

    /// Sets the jump target of a jump (no effect on other ops).
    pub(crate) fn set_target(&mut self, to: u32) {
        use Op::*;
        match self {
            JumpIfFalse { target, .. }
            | JumpUnlessLt { target, .. }
            | JumpUnlessGt { target, .. }
            | JumpUnlessLe { target, .. }
            | JumpUnlessGe { target, .. }
            | JumpUnlessEq { target, .. }
            | JumpUnlessNeq { target, .. }
            | Jump { target } => *target = to,
            _ => {}
        }
    }
}

// ---- Scalar semantics, shared by the interpreter and the load-time constant folder. ----

/// Truth of a value used as a condition: non-zero and not NaN.
#[inline(always)]
pub(crate) fn truthy(v: f64) -> bool {
    !(v == 0.0 || v.is_nan())
}

#[inline(always)]
fn b2f(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// Limits `v` to `[lo, hi]`; NaN stays NaN (unlike `f64::clamp`'s inputs or `f64::max`).
#[inline(always)]
pub(crate) fn limit(v: f64, lo: f64, hi: f64) -> f64 {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

/// `min` that propagates NaN.
#[inline(always)]
fn min_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

/// `max` that propagates NaN.
#[inline(always)]
fn max_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The `n`-th root of `x`; real odd roots of negative numbers are defined.
#[inline]
pub(crate) fn root(x: f64, n: f64) -> f64 {
    if n == 2.0 {
        x.sqrt()
    } else if x < 0.0 && n.fract() == 0.0 && n.rem_euclid(2.0) == 1.0 {
        -(-x).powf(1.0 / n)
    } else {
        x.powf(1.0 / n)
    }
}

#[inline(always)]
fn log_base(x: f64, base: f64) -> f64 {
    x.ln() / base.ln()
}

/// A one-argument operator, exactly as its op computes it.
#[inline(always)]
pub(crate) fn unary(op: UnOp, x: f64) -> f64 {
    match op {
        UnOp::Neg => -x,
        UnOp::Not => b2f(!truthy(x)),
        UnOp::Abs => x.abs(),
        UnOp::Sin => x.sin(),
        UnOp::Cos => x.cos(),
        UnOp::Tan => x.tan(),
        UnOp::Asin => x.asin(),
        UnOp::Acos => x.acos(),
        UnOp::Atan => x.atan(),
        UnOp::Exp => x.exp(),
        UnOp::Ln => x.ln(),
        UnOp::Log10 => x.log10(),
        UnOp::Sqrt => x.sqrt(),
        UnOp::Floor => x.floor(),
        UnOp::Ceil => x.ceil(),
    }
}

/// A two-argument operator, exactly as its op computes it.
#[inline(always)]
pub(crate) fn binary(op: BinOp, a: f64, b: f64) -> f64 {
    match op {
        BinOp::Sub => a - b,
        BinOp::Div => a / b,
        BinOp::Pow => a.powf(b),
        BinOp::Atan2 => a.atan2(b),
        BinOp::Log => log_base(a, b),
        BinOp::Root => root(a, b),
        BinOp::Lt => b2f(a < b),
        BinOp::Gt => b2f(a > b),
        BinOp::Le => b2f(a <= b),
        BinOp::Ge => b2f(a >= b),
        BinOp::Eq => b2f(a == b),
        BinOp::Neq => b2f(a != b),
    }
}

/// One step of an n-ary operator's left fold, exactly as its op computes it.
#[inline(always)]
pub(crate) fn nary(op: NaryOp, a: f64, b: f64) -> f64 {
    match op {
        NaryOp::Add => a + b,
        NaryOp::Mul => a * b,
        NaryOp::Min => min_nan(a, b),
        NaryOp::Max => max_nan(a, b),
        NaryOp::And => b2f(truthy(a) && truthy(b)),
        NaryOp::Or => b2f(truthy(a) || truthy(b)),
        NaryOp::Xor => b2f(truthy(a) != truthy(b)),
    }
}

/// `x` as a `u32` index or offset.
///
/// # Panics
/// Beyond `u32::MAX` (tables or breakpoint pools of over 4 billion values).
fn u32_index(x: usize) -> u32 {
    u32::try_from(x).unwrap_or_else(|_| panic!("DAVE-ML model too large: index {x}"))
}

// ---- Locators. ----

/// What a [`Locator`] is made from: one function input through one breakpoint set.
#[derive(Debug, Clone)]
pub(crate) struct LocatorSpec {
    /// Slot of the input variable.
    pub slot: u32,
    /// `independentVarRef` `min` (or -inf).
    pub lo: f64,
    /// `independentVarRef` `max` (or +inf).
    pub hi: f64,
    /// Extrapolate below the first breakpoint (else hold).
    pub extrap_lo: bool,
    /// Extrapolate above the last breakpoint (else hold).
    pub extrap_hi: bool,
    pub bp: Arc<Breakpoints>,
}

impl LocatorSpec {
    /// Same inputs, same result: can share one cell.
    pub(crate) fn same_as(&self, o: &LocatorSpec) -> bool {
        self.slot == o.slot
            && self.lo.to_bits() == o.lo.to_bits()
            && self.hi.to_bits() == o.hi.to_bits()
            && self.extrap_lo == o.extrap_lo
            && self.extrap_hi == o.extrap_hi
            && Arc::ptr_eq(&self.bp, &o.bp)
    }
}

/// Locates one function input in one breakpoint set: the cell `(i, t)` that the table
/// kernels then interpolate in. Shared by every function that reads the same variable
/// through the same breakpoints with the same limits (e.g. the 13 `alpha` tables of the
/// F-16), so each is located once per evaluation.
#[derive(Debug, Clone)]
pub(crate) struct Locator {
    /// Slot of the input variable.
    slot: u32,
    /// Offset of the breakpoints in [`Program`]'s breakpoint pool.
    off: u32,
    /// Number of breakpoints (>= 1).
    n: u32,
    /// The last cell: `n - 2` (0 when `n == 1`).
    max_i: u32,
    /// Extrapolate below the first breakpoint (else hold).
    extrap_lo: bool,
    /// Extrapolate above the last breakpoint (else hold).
    extrap_hi: bool,
    /// `lo <= first` and `hi >= last`: strictly inside the breakpoints an input is never
    /// limited, so the interior can be tested before limiting.
    plain: bool,
    /// The first and last breakpoints.
    first: f64,
    last: f64,
    lo: f64,
    hi: f64,
    /// `(n - 1) / (last - first)` when the breakpoints are nearly evenly spaced (each
    /// within a quarter step of its even position), else 0: the first guess of a search
    /// that [`Locator::search`] then corrects, so it only affects speed.
    inv_step: f64,
}

impl Locator {
    fn new(spec: &LocatorSpec, off: u32) -> Locator {
        let v = spec.bp.values();
        let n = v.len();
        let (first, last) = (v[0], v[n - 1]);
        let mut inv_step = 0.0;
        if n >= 3 {
            let k = (n - 1) as f64 / (last - first);
            let even = v
                .iter()
                .enumerate()
                .all(|(j, &b)| ((b - first) * k - j as f64).abs() <= 0.25);
            if k.is_finite() && k > 0.0 && even {
                inv_step = k;
            }
        }
        Locator {
            slot: spec.slot,
            off,
            n: u32_index(n),
            max_i: u32_index(n.saturating_sub(2)),
            extrap_lo: spec.extrap_lo,
            extrap_hi: spec.extrap_hi,
            plain: spec.lo <= first && spec.hi >= last,
            first,
            last,
            lo: spec.lo,
            hi: spec.hi,
            inv_step,
        }
    }

    /// The input `x` limited to `[lo, hi]`, then located in the breakpoints `v` (this
    /// locator's, `v.len() == n`): `i` is the lower breakpoint of the cell, `t` the
    /// fraction across it, in `[0, 1]` when holding and beyond it on a side that
    /// extrapolates. Single-point sets give `(0, 0)`; NaN gives `(0, NaN)`. Always
    /// `i <= n - 2` (`i == 0` when `n == 1`), which the kernels rely on.
    ///
    /// `hint` is the cell found last time: when `x` is still in it (the usual case from
    /// one evaluation to the next) it is kept without a search. The result does not
    /// depend on the hint: in the interior it is the unique `i` with
    /// `v[i] <= x < v[i + 1]`, as a binary search finds it.
    #[inline(always)]
    fn locate(&self, v: &[f64], x: f64, hint: usize) -> (usize, f64) {
        // Strictly inside (so not NaN, n >= 2, and not limited when `plain`): neither
        // limiting, extrapolation nor clamping applies.
        if self.plain && x > self.first && x < self.last {
            let i = hint.min(self.max_i as usize);
            debug_assert!(i + 1 < v.len());
            // SAFETY: `first < last`, so `n >= 2` (`validate` checked `first`, `last`
            // and `max_i == n - 2` against the breakpoints), so `i + 1 <= n - 1`.
            let (a, b) = unsafe { (*v.get_unchecked(i), *v.get_unchecked(i + 1)) };
            if a <= x && x < b {
                return (i, (x - a) / (b - a));
            }
        }
        self.locate_slow(v, x)
    }

    /// [`locate`](Self::locate) without a hint: the limits, the ends and a search.
    #[inline(never)]
    fn locate_slow(&self, v: &[f64], x: f64) -> (usize, f64) {
        let x = limit(x, self.lo, self.hi);
        let n = v.len();
        if n >= 2 {
            let (first, last) = (v[0], v[n - 1]);
            if x > first && x < last {
                let i = self.search(v, x).min(n - 2);
                return (i, (x - v[i]) / (v[i + 1] - v[i]));
            }
            if self.extrap_lo && x < first {
                return (0, (x - first) / (v[1] - first));
            }
            if self.extrap_hi && x > last {
                return (n - 2, (x - v[n - 2]) / (last - v[n - 2]));
            }
            // Clamped at the ends (extrapolate="neither"), as the tables module does.
            if x.is_nan() {
                return (0, f64::NAN);
            }
            if x <= first {
                return (0, 0.0);
            }
            return (n - 2, 1.0);
        }
        (0, if x.is_nan() { f64::NAN } else { 0.0 })
    }

    /// The `i` with `v[i] <= x < v[i + 1]`, for `v[0] < x < v[n - 1]` (`n >= 2`).
    fn search(&self, v: &[f64], x: f64) -> usize {
        let n = v.len();
        if self.inv_step > 0.0 {
            // `x > v[0]`, so the guess is >= 0 (the cast saturates anyway).
            let mut i = (((x - v[0]) * self.inv_step) as usize).min(n - 2);
            // Both loops stop inside: v[0] < x and x < v[n - 1].
            while i > 0 && x < v[i] {
                i -= 1;
            }
            while i + 2 < n && x >= v[i + 1] {
                i += 1;
            }
            i
        } else {
            // `v[0] <= x`, so the partition point is >= 1.
            v.partition_point(|&b| b <= x).saturating_sub(1)
        }
    }
}

// ---- Table kernels. ----

/// Table functions of one shape (1 to 3 dimensions) read through the same cells: the
/// cell arithmetic is done once for all of them. Offsets are into [`Program`]'s pools.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Group {
    /// Cell of each axis (the first `dims`; the rest 0).
    c: [u32; 3],
    /// Stride of each axis but the last (whose stride is 1).
    st: [u32; 2],
    /// Offset to the next breakpoint of each axis (its stride, or 0 on a single point).
    sp: [u32; 3],
    /// The tables: entries `start..start + count`.
    start: u32,
    count: u32,
}

impl Group {
    fn same_shape(&self, o: &Group) -> bool {
        (self.c, self.st, self.sp) == (o.c, o.st, o.sp)
    }
}

/// One table of a [`Group`]: its output slot and the offset of its data.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Entry {
    dst: u32,
    base: u32,
}

/// A table function of 4 or more inputs (checked indexing; rare).
#[derive(Debug, Clone)]
pub(crate) struct KernelN {
    dst: u32,
    cells: Box<[u32]>,
    base: usize,
    strides: [usize; MAX_DIMS],
    steps: [usize; MAX_DIMS],
}

/// A compiled, validated program: ops, locators, kernels and the pooled table data.
#[derive(Debug, Clone)]
pub(crate) struct Program {
    ops: Box<[Op]>,
    n_slots: usize,
    locators: Box<[Locator]>,
    /// Every locator's breakpoints, concatenated.
    bps: Box<[f64]>,
    groups: Box<[Group]>,
    entries: Box<[Entry]>,
    kn: Box<[KernelN]>,
    /// Every table's data (each table once), concatenated.
    data: Box<[f64]>,
}

/// Collects locators and tables while the ops are generated, then validates.
#[derive(Debug, Default)]
pub(crate) struct ProgramBuilder {
    specs: Vec<LocatorSpec>,
    locators: Vec<Locator>,
    bps: Vec<f64>,
    groups: Vec<Group>,
    entries: Vec<Entry>,
    kn: Vec<KernelN>,
    data: Vec<f64>,
    /// Tables already pooled, with their offsets.
    tables: Vec<(Arc<GriddedTable>, u32)>,
}

impl ProgramBuilder {
    /// The cell of `spec`, shared with an identical one added before.
    pub(crate) fn locator(&mut self, spec: LocatorSpec) -> u32 {
        if let Some(k) = self.specs.iter().position(|o| o.same_as(&spec)) {
            return k as u32;
        }
        let off = u32_index(self.bps.len());
        self.bps.extend_from_slice(spec.bp.values());
        self.locators.push(Locator::new(&spec, off));
        self.specs.push(spec);
        (self.specs.len() - 1) as u32
    }

    /// Number of cells (distinct locators) so far.
    pub(crate) fn num_cells(&self) -> usize {
        self.locators.len()
    }

    /// Adds the look-up of `table` into slot `dst` from `cells` (one per axis, made by
    /// [`locator`](Self::locator) from the table's own breakpoint sets) to `ops`: into
    /// the batch op at the end of `ops` when it is one of the same dimension, else as a
    /// new op.
    pub(crate) fn lookup(
        &mut self,
        ops: &mut Vec<Op>,
        dst: u32,
        cells: &[u32],
        table: &Arc<GriddedTable>,
    ) {
        let base = match self.tables.iter().find(|(t, _)| Arc::ptr_eq(t, table)) {
            Some(&(_, off)) => off,
            None => {
                let off = u32_index(self.data.len());
                self.data.extend_from_slice(table.data());
                self.tables.push((table.clone(), off));
                off
            }
        };
        let axes = table.axes();
        let mut strides = [0usize; MAX_DIMS];
        let mut steps = [0usize; MAX_DIMS];
        let mut s = 1usize;
        for k in (0..axes.len()).rev() {
            strides[k] = s;
            steps[k] = if axes[k].len() > 1 { s } else { 0 };
            s *= axes[k].len();
        }
        let u = u32_index;
        let dims = cells.len();
        if !(1..=3).contains(&dims) {
            self.kn.push(KernelN {
                dst,
                cells: cells.into(),
                base: base as usize,
                strides,
                steps,
            });
            ops.push(Op::LookupN {
                k: u(self.kn.len() - 1),
            });
            return;
        }
        let mut g = Group {
            c: [0; 3],
            st: [0; 2],
            sp: [0; 3],
            start: u(self.entries.len()),
            count: 1,
        };
        for k in 0..dims {
            g.c[k] = cells[k];
            g.sp[k] = u(steps[k]);
            if k + 1 < dims {
                g.st[k] = u(strides[k]);
            }
        }
        self.entries.push(Entry { dst, base });
        let n_groups = u(self.groups.len());
        // Into the group, or the batch, at the end of the program if it fits.
        let batch = match ops.last_mut() {
            Some(Op::Lookup1 { start, count }) if dims == 1 => Some((start, count)),
            Some(Op::Lookup2 { start, count }) if dims == 2 => Some((start, count)),
            Some(Op::Lookup3 { start, count }) if dims == 3 => Some((start, count)),
            _ => None,
        };
        match batch {
            Some((start, count)) if *start + *count == n_groups => match self.groups.last_mut() {
                Some(last) if last.same_shape(&g) && last.start + last.count == g.start => {
                    last.count += 1
                }
                _ => {
                    self.groups.push(g);
                    *count += 1;
                }
            },
            _ => {
                self.groups.push(g);
                let (start, count) = (n_groups, 1);
                ops.push(match dims {
                    1 => Op::Lookup1 { start, count },
                    2 => Op::Lookup2 { start, count },
                    _ => Op::Lookup3 { start, count },
                });
            }
        }
    }

    /// Validates `ops` over `n_slots` slots with what was collected (see the module
    /// docs), and builds the program.
    ///
    /// # Panics
    /// If any index is out of range: a code-generator bug ("fdm internal bug"), caught
    /// here at load rather than in [`Program::run`].
    pub(crate) fn finish(self, mut ops: Vec<Op>, n_slots: usize) -> Program {
        ops.push(Op::End);
        let p = Program {
            ops: ops.into_boxed_slice(),
            n_slots,
            locators: self.locators.into_boxed_slice(),
            bps: self.bps.into_boxed_slice(),
            groups: self.groups.into_boxed_slice(),
            entries: self.entries.into_boxed_slice(),
            kn: self.kn.into_boxed_slice(),
            data: self.data.into_boxed_slice(),
        };
        if let Err(e) = p.validate() {
            panic!("fdm internal bug: invalid DAVE-ML program: {e}");
        }
        p
    }
}

impl Program {
    /// Number of located cells a state needs.
    pub(crate) fn num_cells(&self) -> usize {
        self.locators.len()
    }

    /// The ops (without the final `End`), for tests and diagnostics.
    #[cfg(test)]
    pub(crate) fn ops(&self) -> &[Op] {
        &self.ops[..self.ops.len() - 1]
    }

    /// Checks every index the program can use (the module docs list what and why).
    fn validate(&self) -> Result<(), String> {
        fn batch<T>(ks: &[T], start: u32, count: u32) -> Option<&[T]> {
            let start = start as usize;
            ks.get(start..start.checked_add(count as usize)?)
        }
        let n_ops = self.ops.len();
        let n_cells = self.locators.len();
        let slot = |s: u32, what: &str| -> Result<(), String> {
            if (s as usize) < self.n_slots {
                Ok(())
            } else {
                Err(format!("{what}: slot {s} >= {}", self.n_slots))
            }
        };
        // Breakpoint count of each cell.
        let mut n_of = Vec::with_capacity(n_cells);
        for (k, l) in self.locators.iter().enumerate() {
            slot(l.slot, &format!("locator {k}"))?;
            let end = l.off as usize + l.n as usize;
            if l.n == 0 || end > self.bps.len() {
                return Err(format!("locator {k}: breakpoints {}..{end}", l.off));
            }
            let v = &self.bps[l.off as usize..end];
            if l.max_i as usize != v.len().saturating_sub(2)
                || l.first.to_bits() != v[0].to_bits()
                || l.last.to_bits() != v[v.len() - 1].to_bits()
            {
                return Err(format!("locator {k}: ends or last cell"));
            }
            n_of.push(l.n as usize);
        }
        // Largest data index a kernel reads, given cell `i <= n - 2` (or 0 when n == 1).
        let data_len = self.data.len();
        let table = |what: &str, base: usize, axes: &[(u32, usize, usize)]| {
            let mut max = base;
            for &(c, stride, step) in axes {
                let n = *n_of
                    .get(c as usize)
                    .ok_or_else(|| format!("{what}: cell {c} >= {n_cells}"))?;
                if step != if n > 1 { stride } else { 0 } {
                    return Err(format!("{what}: step {step} for stride {stride}, n {n}"));
                }
                max = (n - 1)
                    .checked_mul(stride)
                    .and_then(|x| x.checked_add(max))
                    .ok_or_else(|| format!("{what}: index overflow"))?;
            }
            if max < data_len {
                Ok(())
            } else {
                Err(format!("{what}: data index {max} >= {data_len}"))
            }
        };
        let mut located = vec![false; n_cells];
        // End of the furthest forward jump seen so far: ops before it may be skipped.
        let mut skipped_until = 0usize;
        for (pc, op) in self.ops.iter().enumerate() {
            let what = format!("op {pc} {op:?}");
            let mut bad = None;
            let mut copy = *op;
            copy.map_slots(|s| {
                if slot(s, &what).is_err() {
                    bad = Some(s);
                }
                s
            });
            if let Some(s) = bad {
                return Err(format!("{what}: slot {s} >= {}", self.n_slots));
            }
            if (*op == Op::End) != (pc + 1 == n_ops) {
                return Err(format!("{what}: End must be the last op, and only it"));
            }
            if let Some(t) = op.target() {
                let t = t as usize;
                if t <= pc || t >= n_ops {
                    return Err(format!(
                        "{what}: jump target {t} not in {}..{n_ops}",
                        pc + 1
                    ));
                }
                skipped_until = skipped_until.max(t);
            }
            let conditional = pc < skipped_until;
            let need = |cells: &[u32]| -> Result<(), String> {
                for &c in cells {
                    if !located.get(c as usize).copied().unwrap_or(false) {
                        return Err(format!("{what}: cell {c} not located before"));
                    }
                }
                if conditional {
                    return Err(format!("{what}: table look-up inside a jump"));
                }
                Ok(())
            };
            match *op {
                Op::Locate { loc } => {
                    if conditional || loc as usize >= n_cells {
                        return Err(format!("{what}: conditional or unknown locator"));
                    }
                    located[loc as usize] = true;
                }
                Op::Lookup1 { start, count }
                | Op::Lookup2 { start, count }
                | Op::Lookup3 { start, count } => {
                    let dims = match op {
                        Op::Lookup1 { .. } => 1,
                        Op::Lookup2 { .. } => 2,
                        _ => 3,
                    };
                    let gs = batch(&self.groups, start, count).ok_or(format!("{what}: groups"))?;
                    for g in gs {
                        need(&g.c[..dims])?;
                        let es = batch(&self.entries, g.start, g.count)
                            .ok_or(format!("{what}: entries"))?;
                        for e in es {
                            slot(e.dst, &what)?;
                            let axes: Vec<_> = (0..dims)
                                .map(|k| {
                                    let stride = if k + 1 < dims { g.st[k] } else { 1 };
                                    (g.c[k], stride as usize, g.sp[k] as usize)
                                })
                                .collect();
                            table(&what, e.base as usize, &axes)?;
                        }
                    }
                }
                Op::LookupN { k } => {
                    let g = self
                        .kn
                        .get(k as usize)
                        .ok_or(format!("{what}: no kernel"))?;
                    slot(g.dst, &what)?;
                    need(&g.cells)?;
                    let axes: Vec<_> = (g.cells.iter().enumerate())
                        .map(|(a, &c)| (c, g.strides[a], g.steps[a]))
                        .collect();
                    table(&what, g.base, &axes)?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Runs the program over the slots `s` and cells `cells` of a state of this program.
    ///
    /// # Panics
    /// If `s` or `cells` has the wrong length (a state of another model).
    pub(crate) fn run(&self, s: &mut [f64], cells: &mut [(usize, f64)]) {
        assert!(
            s.len() == self.n_slots && cells.len() == self.locators.len(),
            "fdm internal bug: DaveState of another model"
        );
        let s = Raw::new(s);
        let c = Raw::new(cells);
        let ops = self.ops.as_ptr();
        // The next op. It always points into `ops`: it starts at the first, the program
        // ends with `End` (which leaves the loop) and every jump target is < ops.len()
        // (validated).
        let mut pc = ops;
        loop {
            // SAFETY: `pc` points into `ops` (above).
            let op = unsafe { *pc };
            // SAFETY: at most one past the current op, still inside `ops` or its end.
            pc = unsafe { pc.add(1) };
            // SAFETY: `validate` (run by `ProgramBuilder::finish`, the only constructor)
            // checked that every slot operand of every op and kernel is < `n_slots` (=
            // `s.len()`, asserted above), every cell and kernel index is in range, and
            // every kernel's data indices are in `data` for cell indices `i <= n - 2`
            // (`0` for one breakpoint), which `Locator::locate` guarantees. Each cell is
            // written by an unconditional `Locate` of this run before it is read.
            unsafe {
                match op {
                    Op::Copy { dst, a } => s.set(dst, s.get(a)),
                    Op::Neg { dst, a } => s.set(dst, unary(UnOp::Neg, s.get(a))),
                    Op::Not { dst, a } => s.set(dst, unary(UnOp::Not, s.get(a))),
                    Op::Abs { dst, a } => s.set(dst, unary(UnOp::Abs, s.get(a))),
                    Op::Sin { dst, a } => s.set(dst, unary(UnOp::Sin, s.get(a))),
                    Op::Cos { dst, a } => s.set(dst, unary(UnOp::Cos, s.get(a))),
                    Op::Tan { dst, a } => s.set(dst, unary(UnOp::Tan, s.get(a))),
                    Op::Asin { dst, a } => s.set(dst, unary(UnOp::Asin, s.get(a))),
                    Op::Acos { dst, a } => s.set(dst, unary(UnOp::Acos, s.get(a))),
                    Op::Atan { dst, a } => s.set(dst, unary(UnOp::Atan, s.get(a))),
                    Op::Exp { dst, a } => s.set(dst, unary(UnOp::Exp, s.get(a))),
                    Op::Ln { dst, a } => s.set(dst, unary(UnOp::Ln, s.get(a))),
                    Op::Log10 { dst, a } => s.set(dst, unary(UnOp::Log10, s.get(a))),
                    Op::Sqrt { dst, a } => s.set(dst, unary(UnOp::Sqrt, s.get(a))),
                    Op::Floor { dst, a } => s.set(dst, unary(UnOp::Floor, s.get(a))),
                    Op::Ceil { dst, a } => s.set(dst, unary(UnOp::Ceil, s.get(a))),
                    Op::Add { dst, a, b } => s.set(dst, nary(NaryOp::Add, s.get(a), s.get(b))),
                    Op::Sub { dst, a, b } => s.set(dst, binary(BinOp::Sub, s.get(a), s.get(b))),
                    Op::Mul { dst, a, b } => s.set(dst, nary(NaryOp::Mul, s.get(a), s.get(b))),
                    Op::Div { dst, a, b } => s.set(dst, binary(BinOp::Div, s.get(a), s.get(b))),
                    Op::Pow { dst, a, b } => s.set(dst, binary(BinOp::Pow, s.get(a), s.get(b))),
                    Op::Atan2 { dst, a, b } => s.set(dst, binary(BinOp::Atan2, s.get(a), s.get(b))),
                    Op::Log { dst, a, b } => s.set(dst, binary(BinOp::Log, s.get(a), s.get(b))),
                    Op::Root { dst, a, b } => s.set(dst, binary(BinOp::Root, s.get(a), s.get(b))),
                    Op::Min { dst, a, b } => s.set(dst, nary(NaryOp::Min, s.get(a), s.get(b))),
                    Op::Max { dst, a, b } => s.set(dst, nary(NaryOp::Max, s.get(a), s.get(b))),
                    Op::Lt { dst, a, b } => s.set(dst, binary(BinOp::Lt, s.get(a), s.get(b))),
                    Op::Gt { dst, a, b } => s.set(dst, binary(BinOp::Gt, s.get(a), s.get(b))),
                    Op::Le { dst, a, b } => s.set(dst, binary(BinOp::Le, s.get(a), s.get(b))),
                    Op::Ge { dst, a, b } => s.set(dst, binary(BinOp::Ge, s.get(a), s.get(b))),
                    Op::Eq { dst, a, b } => s.set(dst, binary(BinOp::Eq, s.get(a), s.get(b))),
                    Op::Neq { dst, a, b } => s.set(dst, binary(BinOp::Neq, s.get(a), s.get(b))),
                    Op::And { dst, a, b } => s.set(dst, nary(NaryOp::And, s.get(a), s.get(b))),
                    Op::Or { dst, a, b } => s.set(dst, nary(NaryOp::Or, s.get(a), s.get(b))),
                    Op::Xor { dst, a, b } => s.set(dst, nary(NaryOp::Xor, s.get(a), s.get(b))),
                    Op::MulAdd { dst, a, b, c } => s.set(dst, s.get(a) * s.get(b) + s.get(c)),
                    Op::Clamp { dst, lo, hi } => {
                        s.set(dst, limit(s.get(dst), s.get(lo), s.get(hi)))
                    }
                    Op::JumpIfFalse { cond, target } => {
                        if !truthy(s.get(cond)) {
                            pc = ops.add(target as usize);
                        }
                    }
                    Op::JumpUnlessLt { a, b, target } => {
                        if !truthy(binary(BinOp::Lt, s.get(a), s.get(b))) {
                            pc = ops.add(target as usize);
                        }
                    }
                    Op::JumpUnlessGt { a, b, target } => {
                        if !truthy(binary(BinOp::Gt, s.get(a), s.get(b))) {
                            pc = ops.add(target as usize);
                        }
                    }
                    Op::JumpUnlessLe { a, b, target } => {
                        if !truthy(binary(BinOp::Le, s.get(a), s.get(b))) {
                            pc = ops.add(target as usize);
                        }
                    }
                    Op::JumpUnlessGe { a, b, target } => {
                        if !truthy(binary(BinOp::Ge, s.get(a), s.get(b))) {
                            pc = ops.add(target as usize);
                        }
                    }
                    Op::JumpUnlessEq { a, b, target } => {
                        if !truthy(binary(BinOp::Eq, s.get(a), s.get(b))) {
                            pc = ops.add(target as usize);
                        }
                    }
                    Op::JumpUnlessNeq { a, b, target } => {
                        if !truthy(binary(BinOp::Neq, s.get(a), s.get(b))) {
                            pc = ops.add(target as usize);
                        }
                    }
                    Op::Jump { target } => pc = ops.add(target as usize),
                    Op::Locate { loc } => {
                        let l = self.locators.get_unchecked(loc as usize);
                        let (off, n) = (l.off as usize, l.n as usize);
                        let v = self.bps.get_unchecked(off..off + n);
                        let hint = c.get(loc).0;
                        c.set(loc, l.locate(v, s.get(l.slot), hint));
                    }
                    Op::Lookup1 { start, count } => {
                        for g in self.groups_of(start, count) {
                            self.lookup1(g, &s, &c);
                        }
                    }
                    Op::Lookup2 { start, count } => {
                        for g in self.groups_of(start, count) {
                            self.lookup2(g, &s, &c);
                        }
                    }
                    Op::Lookup3 { start, count } => {
                        for g in self.groups_of(start, count) {
                            self.lookup3(g, &s, &c);
                        }
                    }
                    Op::LookupN { k } => {
                        let g = self.kn.get_unchecked(k as usize);
                        s.set(g.dst, self.lookup_n(g, &c));
                    }
                    Op::End => break,
                }
            }
        }
    }

    /// Table datum `k`, unchecked.
    ///
    /// # Safety
    /// `k < data.len()`: a kernel's index for cells its locators produced.
    #[inline(always)]
    unsafe fn at(&self, k: usize) -> f64 {
        debug_assert!(k < self.data.len(), "datum {k} >= {}", self.data.len());
        // SAFETY: the caller's contract.
        unsafe { *self.data.get_unchecked(k) }
    }

    /// Groups `start..start + count`, unchecked.
    ///
    /// # Safety
    /// The range is a validated batch op's.
    #[inline(always)]
    unsafe fn groups_of(&self, start: u32, count: u32) -> &[Group] {
        let (start, count) = (start as usize, count as usize);
        debug_assert!(start + count <= self.groups.len());
        // SAFETY: the caller's contract.
        unsafe { self.groups.get_unchecked(start..start + count) }
    }

    /// The tables of group `g`, unchecked.
    ///
    /// # Safety
    /// `g` is one of this program's groups.
    #[inline(always)]
    unsafe fn entries_of(&self, g: &Group) -> &[Entry] {
        let (start, count) = (g.start as usize, g.count as usize);
        debug_assert!(start + count <= self.entries.len());
        // SAFETY: the caller's contract (validated entry range).
        unsafe { self.entries.get_unchecked(start..start + count) }
    }

    /// Linear interpolation of the 1-D tables of `g`.
    ///
    /// # Safety
    /// `g` is one of this program's 1-D groups and `s`, `c` are the run's slots and cells.
    #[inline(always)]
    unsafe fn lookup1(&self, g: &Group, s: &Raw<f64>, c: &Raw<(usize, f64)>) {
        // SAFETY: as in `run`: validated group, entries, cells and data range.
        unsafe {
            let (i, t) = c.get(g.c[0]);
            let ix = g.sp[0] as usize;
            for e in self.entries_of(g) {
                let k = e.base as usize + i;
                let d0 = self.at(k);
                s.set(e.dst, d0 + t * (self.at(k + ix) - d0));
            }
        }
    }

    /// Bilinear interpolation of the 2-D tables of `g`.
    ///
    /// # Safety
    /// As [`lookup1`](Self::lookup1), for a 2-D group.
    #[inline(always)]
    unsafe fn lookup2(&self, g: &Group, s: &Raw<f64>, c: &Raw<(usize, f64)>) {
        // SAFETY: as in `run`: validated group, entries, cells and data range.
        unsafe {
            let (i, tx) = c.get(g.c[0]);
            let (j, ty) = c.get(g.c[1]);
            let rel = i * g.st[0] as usize + j;
            let (ix, iy) = (g.sp[0] as usize, g.sp[1] as usize);
            for e in self.entries_of(g) {
                let k = e.base as usize + rel;
                let y = crate::tables::cell2_by(|o| self.at(o), k, [ix, iy], [tx, ty]);
                s.set(e.dst, y);
            }
        }
    }

    /// Trilinear interpolation of the 3-D tables of `g`.
    ///
    /// # Safety
    /// As [`lookup1`](Self::lookup1), for a 3-D group.
    #[inline(always)]
    unsafe fn lookup3(&self, g: &Group, s: &Raw<f64>, c: &Raw<(usize, f64)>) {
        // SAFETY: as in `run`: validated group, entries, cells and data range.
        unsafe {
            let (i, tx) = c.get(g.c[0]);
            let (j, ty) = c.get(g.c[1]);
            let (l, tz) = c.get(g.c[2]);
            let rel = i * g.st[0] as usize + j * g.st[1] as usize + l;
            let (ix, iy, iz) = (g.sp[0] as usize, g.sp[1] as usize, g.sp[2] as usize);
            for e in self.entries_of(g) {
                let k = e.base as usize + rel;
                let y = crate::tables::cell3_by(|o| self.at(o), k, [ix, iy, iz], [tx, ty, tz]);
                s.set(e.dst, y);
            }
        }
    }

    /// The general case: sum over the 2^N corners of the cell (checked indexing). Out of
    /// line: it is rare, and inlined it crowds the interpreter loop's registers.
    ///
    /// # Safety
    /// `c` holds this program's cells (indices validated).
    #[inline(never)]
    unsafe fn lookup_n(&self, g: &KernelN, c: &Raw<(usize, f64)>) -> f64 {
        let d = &*self.data;
        let n = g.cells.len();
        let mut base = g.base;
        let mut frac = [0.0f64; MAX_DIMS];
        for (k, &cell) in g.cells.iter().enumerate() {
            // SAFETY: validated cell index.
            let (i, t) = unsafe { c.get(cell) };
            base += i * g.strides[k];
            frac[k] = t;
        }
        if frac[..n].iter().any(|f| f.is_nan()) {
            return f64::NAN;
        }
        let mut sum = 0.0;
        for corner in 0..(1usize << n) {
            let mut w = 1.0;
            let mut idx = base;
            for (k, (&t, &step)) in frac[..n].iter().zip(&g.steps[..n]).enumerate() {
                if corner & (1 << k) != 0 {
                    w *= t;
                    idx += step;
                } else {
                    w *= 1.0 - t;
                }
            }
            if w != 0.0 {
                debug_assert!(idx < d.len(), "datum {idx} >= {}", d.len());
                sum += w * d.get(idx).copied().unwrap_or(f64::NAN);
            }
        }
        sum
    }
}

/// A raw view of a slice for the validated accesses of [`Program::run`]; the length is
/// kept for the debug-build checks only.
struct Raw<T> {
    p: *mut T,
    len: usize,
}

impl<T: Copy> Raw<T> {
    fn new(s: &mut [T]) -> Raw<T> {
        Raw {
            p: s.as_mut_ptr(),
            len: s.len(),
        }
    }

    /// # Safety
    /// `i < len`.
    #[inline(always)]
    unsafe fn get(&self, i: u32) -> T {
        debug_assert!((i as usize) < self.len, "slot {i} >= {}", self.len);
        // SAFETY: the caller's contract.
        unsafe { *self.p.add(i as usize) }
    }

    /// # Safety
    /// `i < len`.
    #[inline(always)]
    unsafe fn set(&self, i: u32, v: T) {
        debug_assert!((i as usize) < self.len, "slot {i} >= {}", self.len);
        // SAFETY: the caller's contract.
        unsafe { *self.p.add(i as usize) = v }
    }
}
