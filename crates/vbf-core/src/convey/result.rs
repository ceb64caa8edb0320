//! The steady state of a case: its regime and its statistics.

/// The regime of the steady state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regime {
    /// No relative motion: the part rides with the track.
    Stick,
    /// Relative sliding, always in contact.
    Slide,
    /// Flight in every period; `HopPeriod(k)` when the motion repeats only every k > 1
    /// cycles (subharmonic hopping).
    Hop,
    HopPeriod(usize),
    /// Not periodic within the cycle budget.
    Irregular,
    /// Sliding down the track ever faster: kinetic friction cannot hold the part against
    /// gravity (μk < tan θt) and it has left the track's motion far behind. No steady
    /// state: its mean velocity is NaN (it grows with the budget).
    Runaway,
}

impl Regime {
    /// `"stick"`, `"slide"`, `"hop"`, `"hop-period-k"`, `"irregular"` or `"runaway"`.
    pub fn name(&self) -> String {
        match self {
            Regime::Stick => "stick".into(),
            Regime::Slide => "slide".into(),
            Regime::Hop => "hop".into(),
            Regime::HopPeriod(k) => format!("hop-period-{k}"),
            Regime::Irregular => "irregular".into(),
            Regime::Runaway => "runaway".into(),
        }
    }

    /// 0 stick, 1 slide, 2 hop (any period), 3 irregular, 4 runaway.
    pub fn code(&self) -> u8 {
        match self {
            Regime::Stick => 0,
            Regime::Slide => 1,
            Regime::Hop | Regime::HopPeriod(_) => 2,
            Regime::Irregular => 3,
            Regime::Runaway => 4,
        }
    }
}

/// The steady state of one case (SI units; forces and powers per unit mass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conveyance {
    /// Mean velocity along the track, m/s, positive up the track.
    pub mean_velocity: f64,
    pub regime: Regime,
    /// Period of the steady state in cycles; 0 when irregular.
    pub period: usize,
    /// Fractions of time sliding (either way), sliding backward (down the track), and in
    /// flight.
    pub slide_fraction: f64,
    pub backward_fraction: f64,
    pub flight_fraction: f64,
    /// Mean number of impacts per cycle.
    pub impacts_per_cycle: f64,
    /// Cycles simulated (including the transient).
    pub cycles: usize,
    /// Mean normal contact force per unit mass, impacts included, m/s². In a periodic
    /// state the normal momentum balance makes it `g cos θt`.
    pub mean_normal_force: f64,
    /// Mean friction force per unit mass along +s, m/s²: `g sin θt` when periodic.
    pub mean_friction_force: f64,
    /// Mean power the moving track delivers to the part, W/kg (periodic states only,
    /// NaN otherwise).
    pub track_power: f64,
    /// Mean power dissipated by sliding friction and impacts, W/kg (periodic only). The
    /// energy balance over a period is `track_power = dissipation + g sin θt · mean_velocity`.
    pub dissipation: f64,
}
