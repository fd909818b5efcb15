//! Windowed time lag between spring force and motor command (docs/model/dep.md §8.5, paper Fig. 6A):
//! over a window of W seconds ending at t, for lags ℓ in [−L, L],
//! `ρ(ℓ) = corr(f[t−W+1 … t], −y[t−W+1−ℓ … t−ℓ])`, pooled over channels (covariances summed
//! before normalising, so that channels that barely move do not add noise), and
//! `lag(t) = Δt · argmax ρ`. Positive: the force follows the command. Keep the lag range below
//! half the period of the motion, or the argmax can jump by a whole period.

/// Pearson correlation pooled over channels: Σ cov / √(Σ var_a · Σ var_b).
fn pooled(pairs: &[(&[f64], &[f64])]) -> f64 {
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (a, b) in pairs {
        let n = a.len() as f64;
        let ma = a.iter().sum::<f64>() / n;
        let mb = b.iter().sum::<f64>() / n;
        for (x, y) in a.iter().zip(b.iter()) {
            sab += (x - ma) * (y - mb);
            saa += (x - ma) * (x - ma);
            sbb += (y - mb) * (y - mb);
        }
    }
    if saa <= 0.0 || sbb <= 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// The highest sample rate the lag search works at. Faster records are averaged down in
/// blocks first, so its cost, windows × (2L/Δt + 1) lags × W/Δt samples × channels, does not
/// grow with the square of the control rate: at 10 kHz it is that of 200 Hz (the lag
/// resolution becomes 5 ms, finer than the 10 ms of the catalog's 100 Hz runs).
pub const MAX_RATE_HZ: f64 = 200.0;

/// Means of consecutive blocks of `k` samples (a partial last block is dropped).
fn block_means(series: &[Vec<f64>], k: usize) -> Vec<Vec<f64>> {
    series
        .iter()
        .map(|s| {
            s.chunks_exact(k)
                .map(|c| c.iter().sum::<f64>() / k as f64)
                .collect()
        })
        .collect()
}

/// Lag series `(t, lag in s, peak correlation)` with a window every `step` samples; records
/// sampled faster than [`MAX_RATE_HZ`] are block-averaged down to it first.
pub fn force_motor_lag(
    force: &[Vec<f64>],
    motor: &[Vec<f64>],
    dt: f64,
    window_s: f64,
    max_lag_s: f64,
    step: usize,
) -> Vec<(f64, f64, f64)> {
    let n = force.first().map_or(0, |f| f.len());
    force_motor_lag_streamed(
        n,
        |from, to| {
            let part = |s: &[Vec<f64>]| s.iter().map(|c| c[from..to].to_vec()).collect();
            (part(force), part(motor))
        },
        dt,
        window_s,
        max_lag_s,
        step,
    )
}

/// Windows computed per block of this many lag points, so only a block's samples are held.
const BLOCK_POINTS: usize = 256;

/// [`force_motor_lag`] over `n` samples that `fetch(from, to)` hands over block by block as
/// (forces, motors), samples `from..to` of each channel: a long record is never held whole.
/// The result is the same, value for value.
pub fn force_motor_lag_streamed(
    n: usize,
    mut fetch: impl FnMut(usize, usize) -> (Vec<Vec<f64>>, Vec<Vec<f64>>),
    dt: f64,
    window_s: f64,
    max_lag_s: f64,
    step: usize,
) -> Vec<(f64, f64, f64)> {
    let k = (1.0 / (dt * MAX_RATE_HZ)).ceil().max(1.0) as usize;
    if k > 1 {
        let (force, motor) = fetch(0, n);
        return force_motor_lag(
            &block_means(&force, k),
            &block_means(&motor, k),
            dt * k as f64,
            window_s,
            max_lag_s,
            (step / k).max(1),
        );
    }
    let step = step.max(1);
    let w = (window_s / dt).round() as usize;
    let lmax = (max_lag_s / dt).round() as isize;
    let mut out = Vec::new();
    if w < 3 || n < w + 2 * lmax as usize + 1 {
        return out;
    }
    let lm = lmax as usize;
    let mut first = w - 1 + lm;
    while first + lm < n {
        // Lag points `first, first + step, …` up to BLOCK_POINTS of them, and the samples
        // their windows and lags reach.
        let mut last = first;
        let mut count = 1;
        while count < BLOCK_POINTS && last + step + lm < n {
            last += step;
            count += 1;
        }
        let base = first + 1 - w - lm;
        let (force, motor) = fetch(base, last + lm + 1);
        let neg: Vec<Vec<f64>> = motor
            .iter()
            .map(|y| y.iter().map(|v| -v).collect())
            .collect();
        let mut end = first;
        while end <= last {
            let e = end - base;
            let mut best = (f64::NEG_INFINITY, 0isize);
            for l in -lmax..=lmax {
                let a = (e as isize + 1 - w as isize - l) as usize;
                let pairs: Vec<(&[f64], &[f64])> = force
                    .iter()
                    .zip(&neg)
                    .map(|(f, y)| (&f[e + 1 - w..=e], &y[a..a + w]))
                    .collect();
                let rho = pooled(&pairs);
                if rho > best.0 {
                    best = (rho, l);
                }
            }
            out.push((end as f64 * dt, best.1 as f64 * dt, best.0));
            end += step;
        }
        first = last + step;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lag search over whole series, written plainly: the streamed search must equal it.
    fn plain(
        force: &[Vec<f64>],
        motor: &[Vec<f64>],
        w: usize,
        lmax: isize,
        step: usize,
        dt: f64,
    ) -> Vec<(f64, f64, f64)> {
        let n = force[0].len();
        let neg: Vec<Vec<f64>> = motor
            .iter()
            .map(|y| y.iter().map(|v| -v).collect())
            .collect();
        let mut out = Vec::new();
        let mut end = w - 1 + lmax as usize;
        while end + (lmax as usize) < n {
            let mut best = (f64::NEG_INFINITY, 0isize);
            for l in -lmax..=lmax {
                let a = (end as isize + 1 - w as isize - l) as usize;
                let pairs: Vec<(&[f64], &[f64])> = force
                    .iter()
                    .zip(&neg)
                    .map(|(f, y)| (&f[end + 1 - w..=end], &y[a..a + w]))
                    .collect();
                let rho = pooled(&pairs);
                if rho > best.0 {
                    best = (rho, l);
                }
            }
            out.push((end as f64 * dt, best.1 as f64 * dt, best.0));
            end += step;
        }
        out
    }

    #[test]
    fn the_streamed_search_equals_the_plain_one_across_blocks() {
        let dt = 0.01;
        // Long enough for several blocks of lag points, and a partial last one.
        let n = 3 * BLOCK_POINTS * 50 + 777;
        let mut rng = 12345u64;
        let mut noise = move || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let motor: Vec<Vec<f64>> = (0..3)
            .map(|c| {
                (0..n)
                    .map(|i| (i as f64 * 0.05 + c as f64).sin() + 0.3 * noise())
                    .collect()
            })
            .collect();
        let force: Vec<Vec<f64>> = motor
            .iter()
            .map(|y| {
                (0..n)
                    .map(|i| -y[i.saturating_sub(17)] + 0.3 * noise())
                    .collect()
            })
            .collect();
        let streamed = force_motor_lag(&force, &motor, dt, 2.0, 0.5, 50);
        let reference = plain(&force, &motor, 200, 50, 50, dt);
        assert_eq!(streamed.len(), reference.len());
        assert!(streamed.len() > 2 * BLOCK_POINTS);
        for (a, b) in streamed.iter().zip(&reference) {
            assert_eq!(
                (a.0.to_bits(), a.1.to_bits(), a.2.to_bits()),
                (b.0.to_bits(), b.1.to_bits(), b.2.to_bits())
            );
        }
        // The 0.17 s delay is found.
        assert!(
            streamed.iter().all(|p| (p.1 - 0.17).abs() < 0.011),
            "{:?}",
            &streamed[..3]
        );
    }

    /// Issue 18, class 7: at 10 kHz the search runs on 200 Hz block means; the lag is still
    /// found, to the 5 ms resolution of that rate.
    #[test]
    fn class_7_lag_cost_is_bounded_at_high_control_rates() {
        let dt = 1e-4;
        let d = 1700; // 0.17 s
        let n = 80_000; // 8 s
        let y: Vec<f64> = (0..n)
            .map(|k| (k as f64 * dt * 5.0).sin() + 0.3 * (k as f64 * dt * 1.3).cos())
            .collect();
        let f: Vec<f64> = (0..n)
            .map(|k| if k >= d { -y[k - d] } else { 0.0 })
            .collect();
        let lags = force_motor_lag(&[f], &[y], dt, 2.0, 0.5, 10_000);
        assert!(lags.len() >= 4, "{}", lags.len());
        for (_, lag, rho) in lags {
            assert!((lag - 0.17).abs() <= 0.005 + 1e-9, "{lag}");
            assert!(rho > 0.99, "{rho}");
        }
    }

    #[test]
    fn recovers_known_delay_with_inverted_sign() {
        let dt = 0.01;
        let d = 17; // force follows the command by 0.17 s, with opposite sign
        let y: Vec<f64> = (0..3000)
            .map(|k| (k as f64 * 0.05).sin() + 0.3 * (k as f64 * 0.013).cos())
            .collect();
        let f: Vec<f64> = (0..3000)
            .map(|k| if k >= d { -y[k - d] } else { 0.0 })
            .collect();
        let lags = force_motor_lag(&[f], &[y], dt, 2.0, 1.0, 100);
        assert!(!lags.is_empty());
        for (_, lag, rho) in lags {
            assert!((lag - 0.17).abs() < 1e-9, "{lag}");
            assert!(rho > 0.999);
        }
    }
}
