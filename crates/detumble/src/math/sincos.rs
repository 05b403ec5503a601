//! Sine and cosine of one angle together, for the joint rotations of the kinematic passes.
//!
//! The method is fdlibm's (Sun Microsystems, 1993; the version in FreeBSD's msun): Cody-Waite
//! reduction `x = n pi/2 + y` with `pi/2` split in 33-bit pieces (`__ieee754_rem_pio2`, its
//! medium-size branch, with the second and third pieces taken only when the first cancels),
//! then the minimax polynomials `__kernel_sin` and `__kernel_cos` on `|y| <= pi/4`, whose error
//! fdlibm bounds below 1 ulp. The reduction is exact for `|x| < 2^19 pi/2`; beyond `1e5 rad`,
//! and for non-finite input, the standard library's `sin_cos` answers. Glibc's `sincos`, which
//! this replaces, spends about twice the instructions (it is correctly rounded in practice and
//! guards the rounding mode); a kinematic pass calls it once per revolute joint.

/// `(sin x, cos x)` of `x` \[rad\], each within 1 ulp of the exact value.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax <= std::f64::consts::FRAC_PI_4 {
        return (kernel_sin(x, 0.0), kernel_cos(x, 0.0));
    }
    // (NaN fails every comparison: it goes to the standard library too)
    if ax >= 1.0e5 || ax.is_nan() {
        return x.sin_cos();
    }
    let (n, y0, y1) = reduce(x);
    let (s, c) = (kernel_sin(y0, y1), kernel_cos(y0, y1));
    quadrant(n, s, c)
}

/// `(sin, cos)` of `n pi/2 + y` from `s = sin y`, `c = cos y`, `n` given by its low two bits
/// (two's complement): an odd `n` swaps them, and the sine is negated for `n mod 4` of 2 or 3,
/// the cosine for 1 or 2. Selected by bit masks, not
/// branches: the quadrant of a random joint angle is not predictable, and a jump table on it
/// mispredicts most of the time.
#[inline(always)]
fn quadrant(n: u64, s: f64, c: f64) -> (f64, f64) {
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let swap = 0u64.wrapping_sub(n & 1);
    let (s2, c2) = ((sb & !swap) | (cb & swap), (cb & !swap) | (sb & swap));
    let (neg_s, neg_c) = ((n & 2) << 62, (n.wrapping_add(1) & 2) << 62);
    (f64::from_bits(s2 ^ neg_s), f64::from_bits(c2 ^ neg_c))
}

/// [`sin_cos`] of two angles \[rad\] at once, bit for bit its results: the same operations
/// lane by lane (which the compiler packs two-wide), the reduction taken for every angle (for
/// `|x| <= pi/4` it is exact, `n = 0`, `y = (x, 0)`, the arguments of the direct branch), and
/// the scalar function for both when either angle needs a case the pair skips (beyond `1e5`,
/// not finite, or cancelling in the reduction's first piece).
#[inline]
pub fn sin_cos2(x: [f64; 2]) -> [(f64, f64); 2] {
    let lanes = |f: &dyn Fn(usize) -> f64| [f(0), f(1)];
    // (NaN fails the comparison too)
    if !(x[0].abs() < 1.0e5 && x[1].abs() < 1.0e5) {
        return [sin_cos(x[0]), sin_cos(x[1])];
    }
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i64;
    let shifted = lanes(&|l| x[l] * std::f64::consts::FRAC_2_PI + SHIFT);
    let fn_ = lanes(&|l| shifted[l] - SHIFT);
    let r = lanes(&|l| x[l] - fn_[l] * PIO2_1);
    let w = lanes(&|l| fn_[l] * PIO2_1T);
    let y0 = lanes(&|l| r[l] - w[l]);
    if exponent(x[0]) - exponent(y0[0]) > 16 || exponent(x[1]) - exponent(y0[1]) > 16 {
        return [sin_cos(x[0]), sin_cos(x[1])];
    }
    let y1 = lanes(&|l| (r[l] - y0[l]) - w[l]);
    let s = lanes(&|l| kernel_sin(y0[l], y1[l]));
    let c = lanes(&|l| kernel_cos(y0[l], y1[l]));
    [quadrant(shifted[0].to_bits(), s[0], c[0]), quadrant(shifted[1].to_bits(), s[1], c[1])]
}

/// `pi/2` in 33-bit pieces: the first, then the remainder after it (fdlibm's `pio2_1`,
/// `pio2_1t`).
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
const PIO2_1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331);
/// `1.5 2^52`: adding and subtracting it rounds `|v| < 2^51` to the nearest integer (no SSE4.1
/// `round` on baseline x86-64).
/// The sum `v + SHIFT` is `SHIFT + n` exactly, so the low bits of its representation are those
/// of `n` (two's complement): the quadrant `n mod 4` without a conversion to an integer.
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// `x = n pi/2 + (y0 + y1)` for `pi/4 < |x| < 1e5`, `|y0| <= pi/4` (fdlibm's medium branch),
/// `n` as the low bits of the first result (see [`SHIFT`]).
#[inline]
fn reduce(x: f64) -> (u64, f64, f64) {
    // pi/2 in pieces: the first 33 bits, then the next 33, then the next 33, each with the
    // remainder after it (the `t` constants)
    const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
    const PIO2_2T: f64 = f64::from_bits(0x3BA3_198A_2E03_7073);
    const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
    const PIO2_3T: f64 = f64::from_bits(0x397B_839A_2520_49C1);
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i64;
    // n = x 2/pi rounded to nearest by the shift (|x 2/pi| < 2^51 here)
    let shifted = x * std::f64::consts::FRAC_2_PI + SHIFT;
    let fn_ = shifted - SHIFT;
    // (n pi/2 exact in the first piece: n < 2^17 and the piece has 33 bits)
    let mut r = x - fn_ * PIO2_1;
    let mut w = fn_ * PIO2_1T;
    let mut y0 = r - w;
    let j = exponent(x);
    if j - exponent(y0) > 16 {
        // cancellation: the second piece, good to 118 bits
        let t = r;
        w = fn_ * PIO2_2;
        r = t - w;
        w = fn_ * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        if j - exponent(y0) > 49 {
            // and the third, 151 bits
            let t = r;
            w = fn_ * PIO2_3;
            r = t - w;
            w = fn_ * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    (shifted.to_bits(), y0, y1)
}

/// `sin(x + y)` for `|x| <= pi/4` and a tail `|y| << |x|` (fdlibm `__kernel_sin`; its
/// coefficients by their bits).
#[inline(always)]
fn kernel_sin(x: f64, y: f64) -> f64 {
    const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
    const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
    const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
    const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
    const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
    const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);
    let z = x * x;
    let v = z * x;
    let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// `cos(x + y)` for `|x| <= pi/4` and a tail `|y| << |x|` (FreeBSD's `__kernel_cos`).
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
    const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
    const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
    const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
    const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
    const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

#[cfg(test)]
mod tests {
    use super::{sin_cos, sin_cos2};

    /// Distance in units in the last place between two finite doubles of the same sign (or
    /// zero).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        let key = |v: f64| {
            let i = v.to_bits() as i64;
            if i < 0 {
                i64::MIN - i
            } else {
                i
            }
        };
        (key(a) - key(b)).unsigned_abs()
    }

    /// Uniform doubles in `[0, 1)` from a xorshift generator seeded with `state`.
    fn xorshift(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Against the standard library (glibc's correctly rounded-in-practice `sincos`) on a
    /// million angles spread over every range a joint or a target angle takes, the reduction's
    /// branches and the points where it cancels (near multiples of pi/2): both results are
    /// faithful (error < 1 ulp), so they are the same double or neighbours, 1 ulp apart.
    #[test]
    fn it_is_within_one_ulp_of_the_standard_library() {
        let mut uniform = xorshift(0x2545_f491_4f6c_dd1d);
        let mut worst = 0;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            let e = ulps(s, s0).max(ulps(c, c0));
            assert!(e <= 1, "x = {x:e}: ({s:e}, {c:e}) against ({s0:e}, {c0:e}), {e} ulp");
            worst = worst.max(e);
        };
        for scale in [1e-9, 1e-3, 0.8, 4.0, 40.0, 1e3, 9e4] {
            for _ in 0..120_000 {
                check(scale * (2.0 * uniform() - 1.0));
            }
        }
        for n in -2000_i32..=2000 {
            let x = f64::from(n) * std::f64::consts::FRAC_PI_2;
            for k in -3_i64..=3 {
                check(f64::from_bits((x.to_bits() as i64 + k) as u64));
            }
        }
        for x in [0.0, -0.0, 1e-300, std::f64::consts::FRAC_PI_4, -std::f64::consts::FRAC_PI_4, 99_999.9] {
            check(x);
        }
        // beyond the reduction and non-finite input: the standard library's own answer
        for x in [1e5, -3e7, 1e300, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            let ((s, c), (s0, c0)) = (sin_cos(x), x.sin_cos());
            assert!(s.to_bits() == s0.to_bits() && c.to_bits() == c0.to_bits() || (s.is_nan() && s0.is_nan()));
        }
        assert!(worst <= 1);
    }

    /// The pair is the single function bit for bit, in each lane and each pairing: on angles
    /// of every range, on both sides of pi/4 (where the single function's direct branch
    /// ends), next to multiples of pi/2 (where the reduction cancels), beyond 1e5 and not
    /// finite (which send both lanes to the single function).
    #[test]
    fn the_pair_is_the_single_function_bit_for_bit() {
        let mut uniform = xorshift(0x9e37_79b9_7f4a_7c15);
        let mut xs = Vec::new();
        for scale in [1e-9, 0.5, 0.8, 4.0, 1e3, 9e4] {
            xs.extend((0..5000).map(|_| scale * (2.0 * uniform() - 1.0)));
        }
        for n in -50_i32..=50 {
            let x = f64::from(n) * std::f64::consts::FRAC_PI_2;
            xs.extend((-2_i64..=2).map(|k| f64::from_bits((x.to_bits() as i64 + k) as u64)));
        }
        let q = std::f64::consts::FRAC_PI_4;
        xs.extend([q, -q, q.next_up(), q.next_down(), (-q).next_up(), (-q).next_down(), 0.0, -0.0, 1e-310]);
        xs.extend([1e5, -1e5, 99_999.9, 3e7, f64::INFINITY, f64::NEG_INFINITY, f64::NAN]);
        let same = |a: (f64, f64), b: (f64, f64)| a.0.to_bits() == b.0.to_bits() && a.1.to_bits() == b.1.to_bits();
        let m = xs.len();
        for (t, &x) in xs.iter().enumerate() {
            // paired with its neighbour in the list and with an angle drawn at random from it
            for y in [xs[(t + 1) % m], xs[(uniform() * m as f64) as usize % m]] {
                let [a, b] = sin_cos2([x, y]);
                let (sa, sb) = (sin_cos(x), sin_cos(y));
                assert!(same(a, sa) || x.is_nan(), "x = {x:e} (with {y:e}): {a:?} against {sa:?}");
                assert!(same(b, sb) || y.is_nan(), "y = {y:e} (with {x:e}): {b:?} against {sb:?}");
            }
        }
    }
}
