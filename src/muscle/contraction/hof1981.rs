//! Hof & van den Berg (1981, J Biomech 14:747, seed 002) Hill model at joint
//! level: torque–angle relation f(φ_c) (eq 3, piecewise linear: 1 up to φ₂,
//! falling linearly to 0 at φ₁ — the dashed line of Fig 7), Hill torque–velocity
//! M_c = M₀ (f − n φ̇_c/b)/(1 + φ̇_c/b) (eqs 4–5) capped at (1 + c) M₀ f in
//! lengthening (eq 6), series elastic component with force-dependent compliance
//! dφ_s/dM = 1/(β (M + M_m)) + 1/K (eq 7), i.e.
//! φ_s = ln((M + M_m)/M_m)/β + M/K (eq 8), exponential parallel element
//! M_p = M_p0 exp(−φ/φ_p) (eq 9), and φ_c = φ + φ_s.
//!
//! State: the SEC torque M_s (= CC torque), N m. Angles grow with shortening.
//! Beyond the eccentric cap the paper's relation is flat (any faster
//! lengthening gives the same torque); to keep the state equation defined the
//! inverse continues there with the Hill curve's slope at the cap.

use super::{Contraction, Integrator, MtcInput, MtcOutput};
use crate::error::Result;
use crate::model::ContractionModel;
use crate::model::{HillParameters, Hof1981Params};
use crate::numerics::brent_root;

/// The Hof & van den Berg 1981 model.
#[derive(Debug, Clone)]
pub struct Hof1981 {
    /// Parameters.
    pub params: Hof1981Params,
    /// Hill parameters (used only for naming and scales).
    pub hill: HillParameters,
}

impl Hof1981 {
    /// Build from parameters.
    pub fn new(hill: HillParameters, params: Hof1981Params) -> Self {
        Self { params, hill }
    }

    /// Torque–angle factor f(φ_c) (eq 3).
    pub fn torque_angle(&self, phi_c: f64) -> f64 {
        let p = &self.params;
        let phi2 = p.phi1 - p.phi1_minus_phi2;
        if phi_c <= phi2 {
            1.0
        } else if phi_c < p.phi1 {
            (p.phi1 - phi_c) / p.phi1_minus_phi2
        } else {
            0.0
        }
    }

    /// SEC stretch φ_s at torque `m` (eq 8).
    pub fn sec_stretch(&self, m: f64) -> f64 {
        let p = &self.params;
        let m = m.max(0.0);
        ((m + p.m_m) / p.m_m).ln() / p.beta + m / p.k
    }

    /// SEC compliance dφ_s/dM (eq 7).
    pub fn sec_compliance(&self, m: f64) -> f64 {
        let p = &self.params;
        1.0 / (p.beta * (m.max(0.0) + p.m_m)) + 1.0 / p.k
    }

    /// CC torque at CC shortening velocity `w` (eqs 5–6).
    pub fn cc_torque(&self, m0: f64, f: f64, w: f64) -> f64 {
        let p = &self.params;
        let x = w / p.b;
        let cap = (1.0 + p.c) * m0 * f;
        if x <= -1.0 {
            return cap;
        }
        let m = m0 * (f - p.n * x) / (1.0 + x);
        m.min(cap)
    }

    /// CC shortening velocity that carries torque `mc` (inverse of eqs 5–6).
    pub fn cc_velocity(&self, m0: f64, f: f64, mc: f64) -> f64 {
        let p = &self.params;
        let m0f = m0 * f;
        let den = |m: f64| (m + p.n * m0).max(1e-12 * (p.m_m + m0));
        let cap = (1.0 + p.c) * m0f;
        if mc <= cap {
            p.b * (m0f - mc) / den(mc)
        } else {
            let w_cap = p.b * (m0f - cap) / den(cap);
            let slope = -p.b * (m0f + p.n * m0) / den(cap).powi(2);
            w_cap + slope * (mc - cap)
        }
    }

    fn angle(&self, input: &MtcInput) -> (f64, f64) {
        let p = &self.params;
        (p.reference_angle - (input.length - p.reference_length) / p.moment_arm, -input.speed / p.moment_arm)
    }

    fn m0(&self, a: f64) -> f64 {
        a.clamp(0.0, 1.0) * self.params.max_active_state
    }

    /// Parallel element torque at joint angle φ (eq 9).
    pub fn pec_torque(&self, phi: f64) -> f64 {
        let p = &self.params;
        if p.pec_m0 == 0.0 { 0.0 } else { p.pec_m0 * (-phi / p.pec_phi0).exp() }
    }
}

impl Contraction for Hof1981 {
    fn model(&self) -> ContractionModel {
        ContractionModel::Hof1981
    }

    fn hill(&self) -> HillParameters {
        self.hill
    }

    fn state_name(&self) -> &'static str {
        "sec_torque_nm"
    }

    fn state_scale(&self) -> f64 {
        self.params.max_active_state.max(self.params.m_m)
    }

    fn equilibrium(&self, input: &MtcInput) -> Result<f64> {
        // SEC stretch rate zero: the CC moves with the joint.
        let (phi, dphi) = self.angle(input);
        let m0 = self.m0(input.activation);
        let r = |m: f64| m - self.cc_torque(m0, self.torque_angle(phi + self.sec_stretch(m)), dphi);
        let hi = (1.0 + self.params.c) * m0 * 1.01 + self.params.m_m;
        if r(0.0) >= 0.0 {
            return Ok(0.0);
        }
        brent_root(&r, 0.0, hi, 1e-12 * self.state_scale(), "hof1981 equilibrium")
    }

    fn evaluate(&self, input: &MtcInput, x: f64) -> (f64, MtcOutput) {
        let (phi, dphi) = self.angle(input);
        let ms = x.max(0.0);
        let m0 = self.m0(input.activation);
        let phi_s = self.sec_stretch(ms);
        let phi_c = phi + phi_s;
        let f = self.torque_angle(phi_c);
        let w = self.cc_velocity(m0, f, ms);
        let dphi_s = w - dphi;
        let mut dms = dphi_s / self.sec_compliance(ms);
        if ms <= 0.0 && dms < 0.0 {
            dms = 0.0;
        }
        let mp = self.pec_torque(phi);
        let torque = ms + mp;
        let r = self.params.moment_arm;
        let out = MtcOutput {
            force: torque / r,
            ce_force: ms / r,
            pee_force: mp / r,
            see_force: ms / r,
            damping_force: 0.0,
            fiber_length: -phi_c * r,
            fiber_velocity: -w * r,
            pennation: 0.0,
            tendon_length: phi_s * r,
            ce_power: ms * w,
            mtc_power: torque * dphi,
        };
        (dms, out)
    }

    fn clamp(&self, x: f64) -> f64 {
        x.max(0.0)
    }

    fn integrator(&self) -> Integrator {
        Integrator::Sdirk2
    }
}
