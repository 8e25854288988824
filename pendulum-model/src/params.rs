//! The physical parameters of the rig (Table 1 of the paper).

/// Physical parameters of the cart-pendulum, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantParams {
    /// `M` \[kg\]: cart mass, with its payload.
    pub cart_mass: f64,
    /// `m` \[kg\]: pendulum mass.
    pub pendulum_mass: f64,
    /// `l` \[m\]: distance from the pivot to the pendulum's centre of mass.
    pub com_distance: f64,
    /// `J` \[kg m^2\]: pendulum inertia about its centre of mass.
    pub inertia: f64,
    /// `c` \[kg m^2/s\]: viscous friction at the pivot.
    pub pivot_friction: f64,
    /// `F` \[kg/s\]: viscous friction of the cart and motor.
    pub cart_friction: f64,
    /// `G` \[N/V\]: motor force per volt of amplifier input.
    pub motor_gain: f64,
    /// `g` \[m/s^2\]: gravitational acceleration.
    pub gravity: f64,
}

impl PlantParams {
    /// Table 1 of the paper.
    pub const TABLE_1: PlantParams = PlantParams {
        cart_mass: 0.96,
        pendulum_mass: 0.12,
        com_distance: 0.26,
        inertia: 1.6e-3,
        pivot_friction: 1.7e-3,
        cart_friction: 23.5,
        motor_gain: 24.7,
        gravity: 9.8,
    };

    /// `alpha = F/(M+m)` \[1/s\]: the cart's velocity decay rate in the decoupled eq (6).
    pub fn alpha(&self) -> f64 {
        self.cart_friction / (self.cart_mass + self.pendulum_mass)
    }

    /// `beta = G/(M+m)` \[m/(s^2 V)\]: cart acceleration per volt in the decoupled eq (6).
    pub const fn beta(&self) -> f64 {
        self.motor_gain / (self.cart_mass + self.pendulum_mass)
    }

    /// `J + m l^2` \[kg m^2\]: the pendulum's inertia about the pivot.
    pub fn pivot_inertia(&self) -> f64 {
        self.inertia + self.pendulum_mass * self.com_distance * self.com_distance
    }
}

impl Default for PlantParams {
    fn default() -> Self {
        Self::TABLE_1
    }
}
