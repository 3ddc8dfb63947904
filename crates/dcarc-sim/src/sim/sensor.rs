//! What the controller of a sampled run measures: every plant kind's sensors
//! behind one trait, applied at step 1 of every sample (the order of events of
//! [`crate::sim`]). The models themselves (noise, quantisation, velocity
//! estimation) are the kinds' (`crate::siso::sensor`, `crate::arm::sensor`),
//! built from [`crate::noise`].

/// A kind's sensors, with their state (noise streams, the previous sample of
/// a difference or a filter): the true plant state in, the measurement out.
pub trait Sensor {
    /// Measures the true plant state `x` into `y` (the same layout; entries a
    /// sensor does not model are copied exactly). Called once per sample, in
    /// time order; allocation-free.
    fn measure(&mut self, x: &[f64], y: &mut [f64]);
}
