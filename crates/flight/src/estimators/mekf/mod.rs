//! Multiplicative (error-state) quaternion Kalman filter with gyro bias — valid
//! at every attitude (no Euler angles inside), for f32 on a board and f64 in
//! simulation.
//!
//! # State
//! The nominal state is the attitude `q` (body-to-world, NED ← FRD) and the gyro
//! bias `b` (rad/s, body). The filter's 6 error states ([`ATT`], [`BIAS`]) are
//!
//! ```text
//! q_true = q ⊗ Exp(δθ)      δθ: body-frame rotation vector (rad), right-multiplicative
//! b_true = b + δb           δb: rad/s
//! ```
//!
//! with covariance `P` (6×6). After each step the error estimate is folded into
//! `q` and `b` and reset to zero (the reset Jacobian `I − ½[δθ]×` is taken as `I`:
//! `|δθ|` per step is a fraction of a degree).
//!
//! # Propagation (gyro)
//! Gyro model `ω_m = ω + b + n_g`, bias random walk `ḃ = n_b`. With `ω = ω_m − b`
//! held over the step and `φ = ω dt`:
//!
//! ```text
//! q⁺ = q ⊗ Exp(φ)
//! δθ⁺ = Log( Exp(−φ) Exp(δθ) Exp(φ − δb dt) ) ≈ R(φ)ᵀ δθ − J_r(φ) dt δb − J_r(φ) dt n_g
//! δb⁺ = δb + n_b dt
//! ```
//!
//! so `Φ = [[A, B], [0, I]]` with `A = R(φ)ᵀ = Exp(−[φ]×)` and `B = −J_r(φ) dt`, the right Jacobian of SO(3)
//!
//! ```text
//! J_r(φ) = I − (1 − cos|φ|)/|φ|² [φ]× + (|φ| − sin|φ|)/|φ|³ [φ]×²
//! ```
//!
//! and, with the white-noise densities `σ_g` (rad/s/√Hz) and `σ_b` (rad/s/√s),
//! `Q = [[σ_g² dt + σ_b² dt³/3, −σ_b² dt²/2], [−σ_b² dt²/2, σ_b² dt]] ⊗ I₃` (the
//! `J_r` factor on the noise is dropped: it is a rotation to first order and
//! `σ_g² I` is isotropic). `P⁺ = Φ P Φᵀ + Q` is computed by 3×3 blocks
//! (`Mekf::propagate`).
//!
//! A gyro's errors are not all white: its scale-factor and cross-axis errors grow with the rate.
//! They enter `Q_θθ` as a white rate noise of density `s_g |ω| · √(1 s)`
//! ([`Params::gyr_scale_error`] `= s_g`): `σ_g² dt` becomes `(σ_g² + s_g² |ω|² · 1 s) dt`. Without
//! it the filter learns the gyro's white noise at rest (tiny on a good MEMS gyro), is certain of
//! its attitude during a fast turn, and stops listening to the magnetometer: on BROAD's slow and
//! fast rotations the heading drifted 4–8° with the reported 1σ at 0.1° (mean NEES in the hundreds).
//!
//! # Measurements
//! The accelerometer's two rows and the magnetometer's (or compass's) row are
//! fused together in one update, and the rest detector's three rows after them,
//! in the Joseph form `P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ` with `S` factored by
//! Cholesky (`fuse_batch`); after all updates `P` is re-symmetrized and its
//! variances clamped ([`ATT_VAR_MIN`], [`ATT_VAR_MAX`], [`BIAS_VAR_MIN`],
//! [`BIAS_VAR_MAX`]).
//!
//! * **Accelerometer** — the direction of gravity. Predicted unit specific force
//!   `ĥ = −R̂ᵀ e_D` ([`specific_force_direction`]); with `R = R̂ Exp(δθ)`,
//!   `h(δθ) = Exp(−[δθ]×) ĥ ≈ ĥ + ĥ × δθ`. Projected on an orthonormal basis
//!   `(e₁, e₂)` of the plane normal to `ĥ` (`e₂ = ĥ × e₁`), the
//!   measurement `z = a/|a|` gives `y = (e₁·z, e₂·z)` and
//!   `H_θ = [−e₂ᵀ; e₁ᵀ]` (because `e₁ × ĥ = −e₂`, `e₂ × ĥ = e₁`),
//!   ([`acc_jacobian`]). The filter takes the world's horizontal axes seen in the body,
//!   `e₁ = R̂ᵀ e_N` and `e₂ = −R̂ᵀ e_E` (the first two rows of `R̂`: orthonormal at every
//!   attitude and free to compute), so `y = ((R̂ z)_N, −(R̂ z)_E)`; the noise being
//!   isotropic, any other basis ([`tangent_basis`] builds one from body axes) rotates `y`
//!   and `H_θ` alike and gives the same update. Noise `r = λ σ_a²/(dt g²)` per axis, `σ_a` the larger of
//!   [`Params::acc_noise_density`] and the density measured from successive samples ("Vibration"). Linear
//!   acceleration is not white noise, so `λ ≥ 1` adapts it:
//!   `λ = max(1, ν̄/`[`ACC_NIS_NOMINAL`]`)²` with `ν̄` the low-pass mean (time constant [`Params::acc_adapt_time`]) of the
//!   normalized innovation squared per degree of freedom `d²/2` computed with
//!   `λ = 1` (each sample's clamped at [`ACC_NIS_SAMPLE_MAX`]). A consistent filter
//!   has `ν̄ ≈ 1` (`λ = 1`, the optimal filter of the white-noise model); during
//!   motion the accelerometer is trusted less. Gated when `| |a| − g |` exceeds
//!   [`Params::acc_norm_gate`] and when the Mahalanobis distance of `y` (with the
//!   inflated noise) exceeds [`Params::acc_innovation_gate`]. A diverged filter
//!   needs no special recovery: its large innovations raise `λ` until they pass
//!   the gate, and it converges at the inflated gain — at full gain and without
//!   the innovation gate once the rest detector says the vehicle is still (`ν̄` is
//!   reset to 1 there: at rest an inconsistent accelerometer means a wrong tilt,
//!   not linear acceleration).
//!
//!   *Low-pass in the quasi-inertial frame* (as VQF): every sample's specific force
//!   is rotated into the estimated world frame, `R̂ a`, and low-passed there by a
//!   second-order Butterworth filter of time constant
//!   `τ = min(`[`Params::acc_lowpass_time`]`, `[`Params::acc_lowpass_fraction`]` · (σ_a/g)/σ_g)`
//!   (a fraction of the filter's own tilt time constant: short for a noisy gyro,
//!   long for a good one). The filter's states turn with every correction (`v ← v + φ × v`,
//!   `φ = R̂ δθ`), so they hold the past specific force as seen in the current
//!   estimate: linear accelerations average out and only the gyro drift within `τ`
//!   lags. The measurement `z` above is then the low-passed direction `R̂ᵀ lp/|lp|` —
//!   except at rest (no linear acceleration to average) and during the first `τ`
//!   after start-up, when it is the raw sample — and while the specific force shows no more
//!   variance about its low-pass than [`ACC_MOTION_RATIO`] times the measured white noise (mean over
//!   [`ACC_MOTION_TIME`]): without linear acceleration to average out the raw sample is the better
//!   measurement, white noise being what the Kalman update is optimal for (a hovering vehicle's
//!   vibration, the synthetic sequences). The consistency `ν̄` is then judged
//!   against `r₀ √(dt/(2τ))` instead of `r₀`: the geometric mean of the white noise's
//!   variance `r₀` and its variance after the low-pass, `r₀ dt/(2τ)` (the low-passed
//!   noise is smaller but correlated over `τ`). The norm gate stays on the raw sample.
//! * **Vibration** — the accelerometer's and the gyro's white noise are measured from successive
//!   samples: for white noise of per-axis variance `σ²` the second difference has
//!   `E|v_k − 2v_{k−1} + v_{k−2}|² = 18σ²`, while a smooth motion adds only its jerk · dt² (on BROAD's
//!   hand-held motions at 286 Hz the accelerometer reads 0.007–0.07 m/s²/√Hz, a hovering vehicle's
//!   vibration 0.26). The mean (over all samples for the first [`NOISE_METER_TIME`], then a low-pass
//!   of that time constant) gives `σ_meas² = mean · dt`. The accelerometer update uses the larger of
//!   it and [`Params::acc_noise_density`], and the propagation the larger of the gyro's and the gyro
//!   white noise in use: a vibrating vehicle's sensors are trusted as little as they deserve, quiet
//!   ones as much as the parameters allow. (At the prototype's hover this took the heading from
//!   100° — lost, the field learned through a wrong tilt — to 0.3°.)
//! * **Gyro noise learned at rest** — with [`Params::gyr_noise_from_rest`], the gyro's
//!   per-sample variance measured by the rest detector gives its white-noise density,
//!   `σ_g² = var · dt / 3`; the smallest value seen is used, never above
//!   [`Params::gyr_noise_density`] (which is the prior for a sensor never seen at rest).
//! * **3-axis magnetometer** — heading only (it must never tilt the estimate:
//!   magnetic disturbances are common, gravity is not). The reference field's
//!   norm and dip are learned over the first [`Params::mag_ref_learn_time`] after
//!   initialization, from samples whose accelerometer agrees with the tilt
//!   ([`MAG_LEARN_NIS_MAX`]); its horizontal direction in the world frame is
//!   [`Params::mag_declination`] (world x = magnetic north by default), and is learned
//!   from the estimate only after a re-adoption or when the filter started without a
//!   magnetic reading. (Learning it after every start would lock the start's heading
//!   error in for good: on BROAD that was a 1–4° heading offset.) With
//!   `w = R̂ m` the horizontal angle `α(w) = atan2(w_y, w_x)` and
//!   `y = wrap(α_ref − α(w))`; with `φ = R̂ δθ` (world) and `dw = φ × w`,
//!   `∂α/∂φ = (−w_z w_x/n, −w_z w_y/n, 1)`, `n = w_x² + w_y²`
//!   ([`mag_heading_jacobian`]): `H_θ = (∂α/∂φ) R̂`, tilt part included, so the
//!   innovation variance `s = H P Hᵀ + r` knows how much of `y` the tilt uncertainty
//!   explains (`|w_z|/√n = tan(dip)`: 2.6 at a dip of 69°), and the gain uses the
//!   tilt–heading covariance. The correction is heading only: the gain's attitude and
//!   bias parts are projected on the rotation about world down, `K ← u uᵀ K` with
//!   `u = R̂ᵀ e_D` (`fuse_heading`; the Joseph form holds for any gain).
//!   Noise `r = (σ_m²/dt + σ_t² |ω|²)/(n/|w|²)`: white noise plus the turn of the field
//!   during the magnetometer's timing uncertainty `σ_t` ([`Params::mag_timing_std`]).
//!   *Magnetic disturbances* (after VQF, Laidig & Seel 2023, section 2.4): the norm and dip of the
//!   current field, low-passed over [`MAG_CURRENT_TIME`], are compared with the reference's;
//!   outside [`Params::mag_norm_gate`] (relative) or [`Params::mag_dip_gate`] the field is
//!   disturbed, and it is fused again only after it has passed both for
//!   [`Params::mag_min_undisturbed_time`] without a break (a disturbance's field wanders through the
//!   gates now and then). While undisturbed the reference norm and dip follow the field with time
//!   constant [`Params::mag_ref_time`] (the field differs a few percent between the places a body
//!   moves through). A field consistent with itself for [`Params::mag_new_time`] while the body
//!   turns faster than [`MAG_NEW_MIN_RATE`] gives the reference its norm and dip (the environment
//!   changed; the reference heading is kept, as in VQF, unless the new field points further from
//!   it than a gated disturbance can turn it, `mag_norm_gate` rad: then it is a new place's field
//!   and its heading is taken from the estimate, without a jump), and so does one consistent for as long
//!   after [`Params::mag_max_rejection_time`] of rejection, turning or not. (An earlier version
//!   re-learned the whole reference, heading included, after 60 s of rejection: on BROAD's trial 33
//!   the attached magnet's field became the reference, and the heading error reached 9°.) The norm
//!   gate is relative to the horizontal field, `|m| cos dip` (a disturbance of norm δ turns the
//!   heading by up to δ/(|m| cos dip)). A field
//!   that passes these tests but whose heading innovation exceeds [`Params::mag_innovation_gate`]
//!   standard deviations is not fused — a magnet attached to the body gives such fields at some
//!   attitudes — unless such fields add up to [`Params::mag_innovation_gate_time`] (then the
//!   heading, not the field, is wrong). One reading's noise `r` is large (8–11° at a dip of
//!   60–69°), so a disturbance that turns the field slowly about the vertical, its norm and dip
//!   kept, passes that gate reading by reading and the heading follows it. The *mean-innovation
//!   gate* sees it: the innovation low-passed over [`Params::mag_innovation_mean_time`] (`ȳ`, gain
//!   `a = dt/(τ + dt)`) has, for a consistent filter, the variance `H P Hᵀ + r a/2` — the heading's
//!   own, and what the low-pass leaves of the white-equivalent reading noise (about 1° over a
//!   second). Beyond [`Params::mag_innovation_mean_gate`] standard deviations of it the field is
//!   refused: the gyro saw no such turn. It is refused for at most
//!   [`Params::mag_max_rejection_time`], VQF's time limit, and then taken as right.
//!   *The home field*: the reference a re-adoption replaces first (the field the filter started
//!   in, its heading the world's north) is kept. Away from it, a field that agrees with the home
//!   field's norm and dip (and not with the reference) for [`Params::mag_min_undisturbed_time`]
//!   brings it back, heading included — the body has left the disturbance or the other place — so
//!   a heading error that a foreign reference had locked in (its heading taken from a drifting
//!   estimate) is corrected instead of kept. The heading's variance is then raised to what it
//!   would be without the foreign fields: its variance when it left home plus the gyro's process
//!   noise since. Meanwhile the heading is the gyro's, with its bias.
//! * **Magnetometer delay** — a magnetometer is often a separate chip, sampled and
//!   filtered apart from the gyro, so its reading lags: on BROAD's IMU by 13 ms, which at
//!   600 °/s is a 8° heading error. The filter estimates the delay `δ` online and reads the
//!   field of now from the delayed sample, `m(t) ≈ m(t − δ̂) − δ̂ ω × m` (the body-frame field
//!   turns by `−ω × m`). The heading innovation `y` then depends on the delay's error as
//!   `y ≈ s (δ − δ̂)` with `s = ∂α/∂δ̂ = (w_y d_x − w_x d_y)/n`, `d = R̂ (ω × m)`: a scalar
//!   Kalman filter with prior std [`Params::mag_delay_std`] updates `δ̂` from each fused
//!   reading (noise `r` as above), clamped to ±[`MAG_DELAY_MAX`], its variance kept above
//!   [`MAG_DELAY_VAR_MIN`]. Both `y` and `s` are high-passed first (time constant
//!   [`MAG_DELAY_HIGHPASS_TIME`]): a slow heading error during a steady turn (constant `s`)
//!   looks like a delay, and only the rate's changes tell them apart. [`Mekf::mag_delay`]
//!   reports the estimate. It is learned only from fields undisturbed for [`MAG_DELAY_TRUST_TIME`]:
//!   the delay is the sensor's and constant, and a disturbed field's innovations (BROAD's trial 35,
//!   a magnet attached to the IMU) had pulled the estimate to −45 ms. The attitude's own update does not know the delay's error
//!   (the two are fused apart, the heading innovation feeds both).
//! * **Hard-iron offset** ([`Params::mag_hard_iron`]) — a magnet or a magnetized
//!   part carried by the body adds a field `b` fixed in the body frame: `m = Rᵀ e + b`. Its
//!   reading is disturbed at most attitudes (the gates reject it) but not at all: where
//!   `|Rᵀ e + b| ≈ |e|` it passes the norm and dip gates with a heading up to `|b|/(|e| cos dip)`
//!   off (on BROAD's trial 35, a magnet 4 cm from the IMU, 20–35°). The gyro alone tells `b`: over
//!   a window of [`HARD_IRON_WINDOW`] whose gyro rotation is `A` (body at its end to body at its
//!   start), a world-fixed field obeys `(I − A) b = m₁ − A m₂`, linear in `b`, free of the attitude
//!   and of the earth field (the rate form `ṁ = −ω × (m − b)` of Troni & Whitcomb 2019's
//!   angular-rate calibration). `b̂` is the least-squares solution over the windows of the last
//!   [`HARD_IRON_MEMORY`] (a vehicle's hard iron is constant over a flight; the memory is VQF's
//!   longest rejection, `mag_max_rejection_time`'s default), with its covariance `s² (Σ (I −
//!   A)ᵀ(I − A))⁻¹` from the residuals' own variance `s²`. Each window starts at the last one's
//!   reading, so their sum telescopes to the long baseline (on BROAD, windows apart gave a mean of
//!   1.80° against 1.74°: trial 35 1.88° against 0.91°, 33 1.67° against 1.99°); the covariance
//!   ignores that shared reading's correlation and so overstates the error (about 2.8 times in
//!   std in the unit test). It is taken off the reading (the delay-corrected one, before the
//!   gates) only when it is established: the body turned about
//!   every axis ([`HARD_IRON_MIN_INFO`]), over [`HARD_IRON_MIN_WINDOWS`] windows, significant
//!   ([`HARD_IRON_CHI2`]), and larger than the norm gate's tolerance `mag_norm_gate · |m| cos dip`
//!   (a smaller offset never takes the field out of the gates, and the estimate's own error on
//!   BROAD, ≈ 1 µT of 44, would then be most of it). The heading noise `r` adds the offset's
//!   error, `g C_b gᵀ · 2τ/dt` with `g = ∂α/∂b = −(−w_y, w_x, 0) R̂ / n`: the offset's error is
//!   the same in every reading, and the heading error it makes changes only as `g` turns with
//!   the body, over about `τ = 1/|ω|` (at most [`HARD_IRON_MEMORY`]); a first-order Gauss–Markov
//!   error of correlation time `τ` has the effect of white noise of density `σ² 2τ`. Taken as
//!   white per reading (`g C_b gᵀ` alone), 100 readings a second of one bias pulled the heading
//!   to it: on BROAD 33 (27 µT at 2 cm) 1.43°, now 1.27°. A window whose residual
//!   disagrees with the corrected offset by more than [`HARD_IRON_CHI2`] (the magnet was taken off
//!   or moved) ends the correction and restarts the estimate. A window sees that only while the
//!   body turns, or when the offset jumps within it: a still body's window (`A = I`) sees only
//!   the offset's own change over the window, and a magnet taken off over seconds stays below
//!   the test. So the norm gate's test is also applied to the raw reading: a raw reading that has
//!   the reference's norm while the corrected one has not, for `mag_min_undisturbed_time`, also
//!   ends the correction (the earth's field is back; a correct offset leaves the corrected
//!   reading with that norm). [`Mekf::hard_iron`] reports it.
//! * **2-axis compass** (paper eq. 10: a body-fixed sensor reading the body
//!   x, y components of a horizontal north `N^I = e_N`). Predicted reading
//!   `n̂ = R̂ᵀ e_N` ([`compass_angle`]), measured `z = atan2(y, x)`,
//!   `h = atan2(n̂_y, n̂_x)`. With `dn = n̂ × δθ`,
//!   `∂h/∂δθ = (n_x n_z, n_y n_z, −(n_x² + n_y²)) / (n_x² + n_y²)`
//!   ([`compass_jacobian`]); level, this is `−ψ` of eq. (10). As for the
//!   magnetometer only the heading component is fused. Rejected when
//!   `n_x² + n_y² <` [`COMPASS_HORIZONTAL_MIN`] (the body is tilted so far that the
//!   2 axes see little of the field).
//! * **Rest** — a rest detector ([`RestDetector`]: low-pass mean and variance of
//!   gyro and accelerometer over [`Params::rest_window`], held for
//!   [`Params::rest_min_time`]) adds the zero-rate pseudo-measurement
//!   `ω_m = b + n_g` (`H = [0, I]`), which learns the bias on all three axes,
//!   heading included, even without a magnetometer. Its thresholds and the pseudo-measurement's
//!   noise come from the gyro's and the accelerometer's noise as the filter has measured it,
//!   not from the parameters, which are priors: noise `(N_g/dt) + rest_rate_std²` with `N_g`
//!   the larger of the white-noise density in use and the still stretch's *long-run* density,
//!   the variance of its 0.25-s block means times the block length ([`REST_BLOCK_TIME`]; the
//!   prior [`Params::gyr_noise_density`] until [`REST_BLOCKS_MIN`] blocks have closed). A noise
//!   correlated over more than a sample — a band-limited gyro, the sway of a body that only
//!   looks still, a controlled hover — shows in the block means and not in successive samples;
//!   taken as white, the pseudo-measurement would pull the bias after it. (With the prior as
//!   the noise, as before, a good gyro's rest taught its bias 500 times more slowly than its
//!   noise allows: on BROAD the prior's 0.29 °/s/√Hz against the 0.005–0.008 measured at rest,
//!   white there, long-run and sample densities alike, plus `rest_rate_std²`. With the
//!   white noise alone, the paper's Table VII hover, whose gyro noise is band-limited to 1 Hz,
//!   went from 0.15 / 0.15 / 0.09° to 0.20 / 0.17 / 0.30°.)
//!
//! # Consistency
//! The attitude covariance the filter reports ([`AttitudeEstimator::attitude_covariance`],
//! `attitude_std`) is `P_θθ + v u uᵀ`: its own `P`, plus the heading error the innovations show
//! and the model does not. `u` is world down in the body frame, `v` the heading innovation's
//! one-second mean `ȳ` (the mean-innovation gate's, [`Params::mag_innovation_mean_time`]) squared,
//! less [`HEADING_EXCESS_MARGIN`] times what the model expects of it (`H P Hᵀ + r a/2`, as the gate
//! has it), low-passed over [`HEADING_EXCESS_TIME`] and floored at 0. Where the field's direction
//! changes along the body's path (a room's field, a few degrees from place to place) or the gyro
//! turns the heading faster than its noise model allows, the heading is off by more than `P`
//! says, and `ȳ` shows it; a field the model describes leaves `v` at 0 and the covariance `P`,
//! exactly. `v` is not fed back into `P`: an error of the reference is not one the updates can
//! correct, and a larger `P` would only make the heading follow the field's wander (the
//! "consider" covariance of Schmidt's filter, for a bias that is not estimated). A field the
//! filter follows closely stays invisible to it.
//!
//! For that field the reported heading variance has a floor: it is at least
//! `(`[`Params::mag_field_error`]` / cos dip)²` once a 3-axis reading has been fused (the
//! reference's dip), `mag_field_error²` for a 2-axis compass: where `P` holds less about world
//! down, `v` is what it lacks. A field error `ε` (a fraction of the field: the magnetometer's
//! calibration residual, the room's field from place to place) across the horizontal field turns
//! the heading by `ε / cos dip`, and the filter, which follows the field, shows it in no
//! innovation. On BROAD's 14 trials (dip 69°: 1.6°) the mean NEES at a reference std of 0.5°
//! goes from 5.57 (by trial 1.2–12.4; six over 6.75) to 2.98 (0.74–7.51; one, 08, whose error
//! is the inclination's); on the synthetic fixture (a level field: 0.57°) from 1.87 to 1.68. The
//! estimates do not change.
//!
//! # Fusion rate
//! An IMU faster than [`Params::fusion_period`] (default 10 ms, 100 Hz) is down-sampled before
//! the Kalman steps, as PX4 EKF2 and ArduPilot's EKF3 do: the bias-corrected gyro steps of an
//! interval are composed exactly into one rotation `ΔR` (eq. (3) one step at a time), the
//! accelerometer and 3-axis magnetometer readings are averaged after turning each into the
//! interval's first body frame, and one sample of the interval's length `T` — rate `Log(ΔR)/T`,
//! readings turned into the frame at the interval's end — goes through propagation and the
//! updates. Between fusions the output is the last fused attitude turned by the gyro since
//! (`q ⊗ ΔR`), with the last fusion's `P` and flags. The noise meters see every raw sample. All
//! noise is given as densities, so the average's variance (`PSD/T`) is what the updates use; the
//! attitude error's own time constants are a second and more, so a 100 Hz fusion loses nothing
//! the filter could use, and every term of `R` that does not shrink with `dt` (the magnetometer's
//! timing term, the innovation-consistency inflation) counts the same whatever the IMU's rate.
//! An interval of one sample (a 100 Hz IMU) fuses that sample unchanged, to the bit. The
//! per-sample cost falls with the rate: on BROAD's 286 Hz, three samples make a fusion.
//!
//! A magnetometer slower than the fusion (10–100 Hz beside a faster gyro, as cheap boards and
//! flight logs have it; the paper's HMC6352 compass gives at most 20 Hz) leaves intervals without
//! a reading; the next reading stands for the time since the last one, its span: its noise (a 2-axis
//! compass's too) is the density over the span (at most
//! [`MAG_READING_SPAN_MAX`], so that after a gap one reading counts no more than the field's
//! correlated error allows), and the magnetometer's timers and means (the reference's learning,
//! the innovation mean, the gates' times, the delay's high-pass) advance by the span, the clock's
//! time. With a reading in every interval the span is the interval, to the bit. (Before, each
//! reading counted as one interval's: at 10 Hz its noise was ten times too large and the timers
//! ran ten times slower than the clock, so a gate held the field refused for minutes: BROAD 01
//! with every 29th reading (9.9 Hz) went from 1.13° to 8.77°, now 1.03°. Over seven trials,
//! `tools/mekf-mag-rate`: 1.62° at the full rate, 1.70° at 71 Hz, 1.89° at 9.9 Hz, where it was
//! 3.20°; VQF online 2.10°, 2.15°, 2.12°.)
//!
//! # Gyro clipping
//! A rate beyond the gyro's full scale reads as the full scale (RepoIMU's T-stick gyro clips at
//! 7.36 rad/s on four of its tests), so the attitude the gyro integrates falls behind by the
//! excess, in one direction, for as long as the motion lasts. The range is
//! [`Params::gyr_range`], or learned as a flat top at each end of each axis apart: the largest
//! magnitude that end has read, kept to the bit for [`GYR_CLIP_REPEATS`] samples in a row (a
//! smooth rate holds its peak for a sample or two) and at least [`GYR_RANGE_MIN`] (a slower
//! steady turn is one), and forgotten when a larger reading comes. The six ends are learned apart
//! because a gyro whose output is calibrated reads its full scale through its own per-axis scale
//! factor and offset, so they differ by a percent or two, beyond [`GYR_CLIP_TOL`]: with one range
//! for all (the largest flat top seen), the ends below it went unrecognized, and with the five
//! fast trials' ends moved by −2 to +1.5 % (`tools/mekf-clipping --uneven`) the mean error was
//! 21.9° (worst 95°), now 11.6° (worst 25°; VQF 21.2°, worst 68°). While an axis reads at its
//! end's range (within
//! [`GYR_CLIP_TOL`]) for a stretch of length `t`, the true rate's excess is taken as a bias of
//! std `σ = GYR_CLIP_EXCESS · range`, so that the angle error about that body axis has std
//! `σ t`: each clipped sample adds `σ² ((t + dt)² − t²)` to that axis' diagonal of `P_θθ`
//! (bounded by [`ATT_VAR_MAX`]), and the samples of the flat top before it was recognized
//! count from its start. The accelerometer and the magnetometer then take the attitude back at
//! the gain that error needs, and their innovation gates, which judge against `P`, let them.
//! The hard-iron window open across a clipped interval is dropped, and the delay is not learned
//! from it: both take the gyro's rotation as exact. With no clipped reading nothing changes (to
//! the bit). On five fast BROAD trials with their gyro clipped at the rate 1 % or 5 % of the
//! samples exceed (`tools/mekf-clipping`, 10 cases) the mean total error is 13.8° (worst 46°)
//! against 37° (worst 111°) without this, and VQF's 20° (worst 66°). The mean NEES there is 175
//! (606 without), not 3: after a clipped stretch the first accelerometer and magnetometer
//! updates take `P` down at once while the linearized update leaves part of a large error, so
//! the reported σ is still too small then.
//!
//! # Start-up
//! On the first sample with a usable accelerometer the attitude is set by TRIAD
//! (accelerometer + magnetometer/compass, [`crate::calibration::attitude_from_acc_mag`])
//! and that sample's gyro is not integrated (it drives the step before t₀) —
//! unless [`AttitudeEstimator::initialize`] was called first.
//!
//! # Example
//! ```
//! use hoverlab_flight::estimators::mekf::{Mekf, Params};
//! use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
//! use nalgebra::Vector3;
//!
//! let mut f = Mekf::new(Params::<f64>::default());
//! let s = ImuSample::new(0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81))
//!     .with_mag(MagReading::Mag3(Vector3::new(0.5, 0.0, 0.8)));
//! let mut est = f.update(&s);
//! for _ in 0..100 {
//!     est = f.update(&s);
//! }
//! assert!(est.q_body_to_world.angle() < 1e-6);
//! assert!(est.heading_observable);
//! ```

use super::AttitudeEstimator;
use super::common::mag_valid;
use crate::attitude::asin_fast;
use crate::calibration::attitude_from_acc_mag;
use crate::types::{
    AttitudeCovariance, AttitudeEstimate, EstimateFlags, Float, Health, ImuSample, MagReading, c, usable_gyro_step,
    usable_vector,
};
use nalgebra::{Matrix3, Matrix6, Quaternion, UnitQuaternion, Vector2, Vector3, Vector6};

mod accelerometer;
mod clipping;
mod downsample;
mod fusion;
mod hard_iron;
mod mag_delay;
mod magnetometer;
mod output;
mod params;
mod propagation;
mod rest;
#[cfg(test)]
mod test_numbers;

use accelerometer::NoiseMeter;
pub use accelerometer::{
    ACC_MOTION_RATIO, ACC_MOTION_TIME, ACC_NIS_NOMINAL, ACC_NIS_SAMPLE_MAX, NOISE_METER_TIME, acc_jacobian, acc_model,
    specific_force_direction, tangent_basis,
};
use clipping::GyroRange;
pub use clipping::{GYR_CLIP_EXCESS, GYR_CLIP_REPEATS, GYR_CLIP_TOL, GYR_RANGE_MIN};
use downsample::Downsample;
pub use fusion::{ATT_VAR_MAX, ATT_VAR_MIN, BIAS_VAR_MAX, BIAS_VAR_MIN};
use fusion::{Rows, condition_covariance, fuse_batch, fuse_heading, fuse_rows, mul3, mul3_bt, mul3v};
use hard_iron::HardIron;
pub use hard_iron::{HARD_IRON_CHI2, HARD_IRON_MEMORY, HARD_IRON_MIN_INFO, HARD_IRON_MIN_WINDOWS, HARD_IRON_WINDOW};
use mag_delay::MagDelay;
pub use mag_delay::{MAG_DELAY_HIGHPASS_TIME, MAG_DELAY_MAX, MAG_DELAY_TRUST_TIME, MAG_DELAY_VAR_MIN};
use magnetometer::MagReference;
pub use magnetometer::{
    ATAN_SERIES_MAX, COMPASS_HORIZONTAL_MIN, HEADING_EXCESS_MARGIN, HEADING_EXCESS_TIME, MAG_CURRENT_TIME,
    MAG_HORIZONTAL_MIN, MAG_LEARN_NIS_MAX, MAG_NEW_MIN_RATE, MAG_READING_SPAN_MAX, atan2_near_zero, compass_angle,
    compass_jacobian, mag_heading, mag_heading_jacobian,
};
use output::inv_norm_near_one;
pub use params::Params;
use params::{Coefficients, DtCache};
pub use propagation::{
    EXP_SERIES_HALF_ANGLE, LOG_SERIES_TAN_HALF, SERIES_ANGLE, error_transition, exp_rotation, log_rotation,
};
pub use rest::{REST_BLOCK_TIME, REST_BLOCKS_MIN, RestDetector};

/// A fusion runs once the gathered samples span this fraction of [`Params::fusion_period`]
/// (so that a sample period just below the fusion period, as 100 Hz timestamps that jitter,
/// still fuses every sample).
pub const FUSION_PERIOD_FILL: f64 = 0.9;

/// First index of the attitude error δθ (body rotation vector, rad) in the error state.
pub const ATT: usize = 0;

/// First index of the gyro-bias error δb (rad/s) in the error state.
pub const BIAS: usize = 3;

/// Everything of [`Mekf`] that evolves.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State<T: Float> {
    q: UnitQuaternion<T>,
    bias: Vector3<T>,
    p: Matrix6<T>,
    initialized: bool,
    /// low-pass mean of the accelerometer's normalized innovation squared per dof (–)
    acc_nis: T,
    /// low-pass mean of the per-axis variance of the specific force about its low-pass ((m/s²)²)
    acc_motion_var: T,
    /// the specific force shows linear acceleration (the low-pass is fused)
    acc_moving: bool,
    /// this step's accelerometer agreed with the tilt (see [`MAG_LEARN_NIS_MAX`])
    tilt_consistent: bool,
    /// the two state vectors (transposed direct form II) of the low-pass filter of the
    /// specific force in the estimated world frame (m/s²); its output is computed, and
    /// used, in the same step
    acc_lp_s: [Vector3<T>; 2],
    /// the low-pass filter has been started
    acc_lp_primed: bool,
    /// the low-pass coefficients `(τ, dt, b₀, a₁, a₂)` they were computed for
    acc_lp_coef: [T; 5],
    /// `√(dt/(2τ))` for the `(τ, dt)` of `acc_lp_coef`
    acc_lp_kappa: T,
    /// time since the low-pass filter was started (s)
    acc_lp_age: T,
    /// the gyro PSD `acc_tau` was computed for (NaN: none yet, unequal to every PSD)
    acc_tau_psd: T,
    /// the low-pass time constant in use for `acc_tau_psd` (s)
    acc_tau: T,
    /// gyro white-noise PSD in use: the parameter's, or less as measured at rest ((rad/s)²/Hz)
    gyr_psd: T,
    /// the magnetometer's delay behind the gyro, as estimated
    mag_delay: MagDelay<T>,
    /// the body-fixed field added to the earth's, as estimated
    hard_iron: HardIron<T>,
    /// the accelerometer's white noise, measured from successive samples
    acc_noise: NoiseMeter<T>,
    /// the gyro's white noise, likewise (its process noise is at least that)
    gyr_noise: NoiseMeter<T>,
    /// the quantities that depend on `dt` only, for the last `dt`
    dtc: DtCache<T>,
    mag: MagReference<T>,
    /// time since the last fusion with a magnetometer (or compass) reading, this one's included
    /// (s): the span the next reading stands for (module docs, "Fusion rate")
    mag_span: T,
    /// world down in the body frame at the last fusion (before its correction): the axis of the
    /// heading error `P` does not hold ([`Mekf::heading_excess`])
    down_body: Vector3<T>,
    /// the reported attitude std ([`Mekf::reported_std`]) of the last fusion: `P` and the heading
    /// excess change only there, so the samples between fusions reuse it
    std: Vector3<T>,
    rest: RestDetector<T>,
    /// the samples gathered since the last fusion
    down: Downsample<T>,
    /// the gyro's range and the variance its clipped readings add
    gyr_range: GyroRange<T>,
    /// a gyro reading of this fusion's interval was clipped: the rate it gives is wrong
    gyr_clipped: bool,
    flags: EstimateFlags,
    health: Health,
}

/// The multiplicative quaternion Kalman filter (see the module docs for the model).
#[derive(Clone, Debug, PartialEq)]
pub struct Mekf<T: Float> {
    params: Params<T>,
    coef: Coefficients<T>,
    state: State<T>,
}

impl<T: Float> Mekf<T> {
    /// A filter with the given tuning; it initializes itself from its first sample.
    pub fn new(params: Params<T>) -> Self {
        let coef = Coefficients::new(&params);
        let state = Self::initial_state(&params, UnitQuaternion::identity(), Vector3::zeros(), false);
        Self { params, coef, state }
    }

    /// The tuning.
    pub fn params(&self) -> &Params<T> {
        &self.params
    }

    /// The error covariance `P` (6×6, indices [`ATT`], [`BIAS`]).
    pub fn covariance(&self) -> &Matrix6<T> {
        &self.state.p
    }

    /// The gyro white-noise density in use (rad/s/√Hz): [`Params::gyr_noise_density`], or
    /// less once measured at rest, but never below what the successive samples show
    /// (module docs, "Vibration").
    pub fn gyr_noise_density(&self) -> T {
        self.gyr_psd_in_use().sqrt()
    }

    /// The gyro white-noise PSD the propagation uses ((rad/s)²/Hz).
    #[inline]
    fn gyr_psd_in_use(&self) -> T {
        self.state.gyr_psd.max(self.state.gyr_noise.psd())
    }

    /// The estimated delay of the magnetometer behind the gyro (s) and its std (module docs,
    /// "Magnetometer delay").
    pub fn mag_delay(&self) -> (T, T) {
        (self.state.mag_delay.delay, self.state.mag_delay.var.sqrt())
    }

    /// The hard-iron offset (module docs, "Hard-iron offset"): the last estimate (body frame, the
    /// magnetometer's unit), whether it is being taken off the reading, and how long it has
    /// been taken off in all (s), and the std of its equation's residuals per axis (the
    /// magnetometer's unit).
    pub fn hard_iron(&self) -> (Vector3<T>, bool, T, T) {
        let h = &self.state.hard_iron;
        (h.estimate, h.active, h.corrected_time, h.residual_std)
    }

    /// The magnetic reference in use: norm (the magnetometer's unit) and dip (rad, positive
    /// down), and whether the current field counts as disturbed; `None` before one was learned.
    pub fn mag_reference(&self) -> Option<(T, T, bool)> {
        let m = &self.state.mag;
        (m.count > T::zero()).then_some((m.norm, m.dip, m.undisturbed_time < self.params.mag_min_undisturbed_time))
    }

    /// Whether the filter has an attitude yet (from TRIAD or [`AttitudeEstimator::initialize`]).
    pub fn is_initialized(&self) -> bool {
        self.state.initialized
    }

    fn initial_state(p: &Params<T>, q: UnitQuaternion<T>, bias: Vector3<T>, initialized: bool) -> State<T> {
        let mut cov = Matrix6::zeros();
        let att_var = p.attitude_init_std * p.attitude_init_std;
        let bias_var = p.gyr_bias_init_std * p.gyr_bias_init_std;
        for i in 0..3 {
            cov[(ATT + i, ATT + i)] = att_var;
            cov[(BIAS + i, BIAS + i)] = bias_var;
        }
        State {
            q,
            bias,
            p: cov,
            initialized,
            tilt_consistent: false,
            acc_nis: T::one(),
            acc_motion_var: T::zero(),
            acc_moving: false,
            acc_lp_s: [Vector3::zeros(); 2],
            acc_lp_primed: false,
            acc_lp_coef: [T::zero(); 5],
            acc_lp_kappa: T::zero(),
            acc_lp_age: T::zero(),
            acc_tau_psd: c(f64::NAN),
            acc_tau: T::zero(),
            gyr_psd: p.gyr_noise_density * p.gyr_noise_density,
            mag_delay: MagDelay::new(p.mag_delay_std),
            hard_iron: HardIron::new(),
            acc_noise: NoiseMeter::new(),
            gyr_noise: NoiseMeter::new(),
            dtc: DtCache::new(),
            mag: MagReference::new(p.mag_declination),
            mag_span: T::zero(),
            down_body: q.inverse_transform_vector(&Vector3::z()),
            // P's diagonal as set above; no heading excess yet
            std: Vector3::repeat(att_var.sqrt()),
            rest: RestDetector::new(),
            down: Downsample::new(),
            gyr_range: GyroRange::new(p.gyr_range),
            gyr_clipped: false,
            flags: EstimateFlags::default(),
            health: Health::default(),
        }
    }

    /// Fold the error estimate into `q`, `b`; re-symmetrize and clamp `P`.
    /// `r_bw` is `R(q)` of the attitude before the correction.
    fn apply_correction(&mut self, dx: &Vector6<T>, r_bw: &Matrix3<T>) {
        let st = &mut self.state;
        let dtheta = dx.fixed_rows::<3>(ATT).into_owned();
        // the low-pass state lives in the estimated world frame: it turns with the correction
        let phi = mul3v(r_bw, &dtheta);
        for v in st.acc_lp_s.iter_mut() {
            *v += phi.cross(v);
        }
        let q = st.q.into_inner() * exp_rotation(&dtheta).into_inner();
        st.q = UnitQuaternion::new_unchecked(q * inv_norm_near_one(q.norm_squared()));
        st.bias += dx.fixed_rows::<3>(BIAS);
        condition_covariance(&mut st.p);
    }

    fn start(&mut self, sample: &ImuSample<T>) -> bool {
        if !usable_vector(&sample.acc_body) {
            return false;
        }
        let Some((q, heading_from_mag)) = attitude_from_acc_mag(&sample.acc_body, &sample.mag) else {
            return false;
        };
        // TRIAD's x is the field's horizontal direction; the world's x is `mag_declination` west of it
        let q = if heading_from_mag {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.params.mag_declination) * q
        } else {
            q
        };
        let health = self.state.health;
        self.state = Self::initial_state(&self.params, q, Vector3::zeros(), true);
        self.state.health = health;
        // without a magnetic reading the heading is arbitrary: the first field seen defines it
        self.state.mag.learn_heading = !heading_from_mag;
        true
    }

    /// The heading error that `P` does not hold (module docs, "Consistency"): world down in the
    /// body frame at the last fusion, `u`, and the variance about it, `v` (rad²): the innovations'
    /// excess, or what `P` lacks of the field's floor, whichever is larger (0 where the model
    /// explains the innovations and `P` is above the floor). The reported attitude covariance is
    /// `P_θθ + v u uᵀ`; the filter's own `P`, and so its gains, do not include it.
    #[inline]
    fn heading_excess(&self) -> (Vector3<T>, T) {
        let st = &self.state;
        let u = st.down_body;
        // what `P` holds about world down, and the floor the field's own error sets
        let in_p = magnetometer::heading_variance(&st.p, &u);
        let below_floor = st.mag.heading_floor_var - in_p;
        (u, st.mag.heading_excess_var.max(below_floor).max(T::zero()))
    }

    /// The reported attitude std per body axis (rad): the diagonal of `P_θθ + v u uᵀ`.
    fn reported_std(&self) -> Vector3<T> {
        let p = &self.state.p;
        let (u, v) = self.heading_excess();
        Vector3::new(
            (p[(ATT, ATT)] + u.x * u.x * v).sqrt(),
            (p[(ATT + 1, ATT + 1)] + u.y * u.y * v).sqrt(),
            (p[(ATT + 2, ATT + 2)] + u.z * u.z * v).sqrt(),
        )
    }

    /// The output, from the state.
    fn output(&self) -> AttitudeEstimate<T> {
        let st = &self.state;
        // between fusions, the attitude turned by the gyro since the last one
        let q = if st.down.n == 0 { st.q } else { st.q * st.down.dq };
        let heading_observable = st.mag.ever_fused
            && st.mag.since_fused <= self.params.mag_max_rejection_time + self.params.mag_ref_learn_time;
        AttitudeEstimate {
            q_body_to_world: q,
            euler_states: None,
            gyro_bias: Some(st.bias),
            attitude_std: Some(st.std),
            rates_body: None,
            heading_observable,
            flags: st.flags,
        }
    }
}

impl<T: Float> AttitudeEstimator<T> for Mekf<T> {
    fn name(&self) -> &'static str {
        "mekf"
    }

    fn update(&mut self, sample: &ImuSample<T>) -> AttitudeEstimate<T> {
        let mut flags = EstimateFlags::default();
        let gyr_ok = usable_gyro_step(sample);
        let acc_ok = usable_vector(&sample.acc_body);
        let mag_valid = mag_valid(&sample.mag);
        if !acc_ok {
            self.state.health.skipped_acc += 1;
        }
        if mag_valid == Some(false) {
            self.state.health.skipped_mag += 1;
        }
        if !gyr_ok {
            // a bad gyro (or dt) holds the state
            self.state.health.skipped_gyr += 1;
            flags.gyr_rejected = true;
            flags.acc_rejected = true;
            flags.mag_rejected = true;
            self.state.flags = flags;
            return self.output();
        }
        if !self.state.initialized {
            let started = self.start(sample);
            flags.acc_rejected = !started;
            flags.mag_rejected = true;
            self.state.flags = flags;
            return self.output();
        }
        // the gyro's range (module docs, "Gyro clipping"), and the white-noise meters, see every sample
        self.state.gyr_range.observe(&sample.gyr_body, sample.dt);
        self.state.gyr_noise.push(&sample.gyr_body, sample.dt);
        if acc_ok {
            self.state.acc_noise.push(&sample.acc_body, sample.dt);
        }
        let bias = self.state.bias;
        self.state.down.push(sample, &bias, acc_ok, mag_valid == Some(true));
        if self.state.down.t < self.params.fusion_period * c::<T>(FUSION_PERIOD_FILL) {
            // between fusions the attitude follows the gyro; flags and P are the last fusion's
            return self.output();
        }
        let fused = self.state.down.take(&bias);
        self.fuse(&fused)
    }

    fn estimate(&self) -> AttitudeEstimate<T> {
        self.output()
    }

    fn initialize(&mut self, q_body_to_world: UnitQuaternion<T>, gyro_bias: Vector3<T>) {
        let (health, range) = (self.state.health, self.state.gyr_range);
        self.state = Self::initial_state(&self.params, q_body_to_world, gyro_bias, true);
        // what was seen of the sensor stays: its health and its range
        self.state.health = health;
        self.state.gyr_range = range;
        let _ = self.state.gyr_range.take();
    }

    fn reset(&mut self) {
        self.state = Self::initial_state(&self.params, UnitQuaternion::identity(), Vector3::zeros(), false);
    }

    fn attitude_covariance(&self) -> Option<AttitudeCovariance<T>> {
        let (u, v) = self.heading_excess();
        Some(AttitudeCovariance::BodyRotation(
            self.state.p.fixed_view::<3, 3>(ATT, ATT).into_owned() + u * u.transpose() * v,
        ))
    }
    fn health(&self) -> Health {
        self.state.health
    }
}

impl<T: Float> Mekf<T> {
    /// One fusion step on a sample of the fusion interval (a raw sample, or the interval's
    /// down-sampled one): propagation, the accelerometer and magnetometer updates, rest.
    fn fuse(&mut self, sample: &ImuSample<T>) -> AttitudeEstimate<T> {
        let mut flags = EstimateFlags::default();
        let dt = sample.dt;
        let acc_ok = usable_vector(&sample.acc_body);
        let mag_valid = mag_valid(&sample.mag);
        self.state.dtc.refresh(&self.params, &self.coef, dt);
        let omega = sample.gyr_body - self.state.bias;
        let dq = self.propagate(&omega, dt);
        // a clipped gyro: the attitude's variance grows with the rate it did not read, and the
        // estimates that take the gyro's rotation as exact (hard iron, delay) skip the interval
        let clip_var = self.state.gyr_range.take();
        self.state.gyr_clipped = clip_var.is_some();
        flags.gyr_clipped = clip_var.is_some();
        if let Some(v) = clip_var {
            for i in 0..3 {
                self.state.p[(ATT + i, ATT + i)] += v[i];
            }
            self.state.hard_iron.interrupt();
        } else if self.params.mag_hard_iron {
            self.state.hard_iron.turn(&dq, dt);
        }

        let mut dx = Vector6::zeros();
        let mut rows = Rows::new();
        let r_bw = self.state.q.to_rotation_matrix().into_inner();
        self.state.down_body = r_bw.row(2).transpose();
        let acc_fused = acc_ok && self.fuse_acc(&sample.acc_body, &r_bw, dt, &mut rows);
        flags.acc_rejected = !acc_fused;

        let mut mag_rows = Rows::new();
        // a slower magnetometer's reading stands for the time since the last one
        self.state.mag_span += dt;
        let mag_fused = match (sample.mag, mag_valid) {
            (MagReading::Mag3(m), Some(true)) => {
                let span = core::mem::replace(&mut self.state.mag_span, T::zero());
                self.fuse_mag3(&m, &omega, &r_bw, span, &mut mag_rows)
            }
            (MagReading::Compass2 { x, y }, Some(true)) => {
                let span = core::mem::replace(&mut self.state.mag_span, T::zero());
                self.fuse_compass(x, y, &r_bw, span, &mut rows)
            }
            _ => false,
        };
        // accelerometer and magnetometer rows in one Joseph update
        fuse_rows::<T, ATT>(&mut self.state.p, &mut dx, &rows);
        if mag_rows.n == 1 {
            let down_body = self.state.down_body;
            fuse_heading(
                &mut self.state.p,
                &mut dx,
                &mag_rows.h[0],
                mag_rows.y[0],
                mag_rows.r[0],
                &down_body,
            );
        }
        flags.mag_rejected = !mag_fused;
        flags.mag_hard_iron =
            self.state.hard_iron.active && matches!((sample.mag, mag_valid), (MagReading::Mag3(_), Some(true)));
        if mag_fused {
            self.state.mag.ever_fused = true;
            self.state.mag.since_fused = T::zero();
        } else {
            self.state.mag.since_fused += dt;
        }

        if acc_ok {
            let bias = self.state.bias;
            // the white noise in use, measured where the sensors show it (module docs, "Rest")
            let inv_dt = T::one() / dt;
            let white = (
                self.gyr_psd_in_use() * inv_dt,
                self.state.acc_noise.psd().max(self.coef.acc_psd) * inv_dt,
            );
            let (p, k, dtc) = (&self.params, &self.coef, &self.state.dtc);
            flags.at_rest = self
                .state
                .rest
                .update(p, k, dtc, white, &sample.gyr_body, &sample.acc_body, &bias);
            if flags.at_rest {
                if self.params.gyr_noise_from_rest {
                    let measured = self.state.rest.gyr_var * dt / c::<T>(3.0);
                    self.state.gyr_psd = measured.min(self.state.gyr_psd);
                }
                // the zero-rate noise: the gyro's at rest, its long-run part included, once the
                // still stretch has measured it; the prior until then (module docs, "Rest")
                let still_noise = self.state.rest.long_run_psd().unwrap_or(self.coef.gyr_psd);
                let psd = self.gyr_psd_in_use().max(still_noise);
                self.fuse_zero_rate(&sample.gyr_body, psd * inv_dt, &mut dx);
            }
        }
        self.apply_correction(&dx, &r_bw);
        self.state.flags = flags;
        self.state.std = self.reported_std();
        self.output()
    }
}
