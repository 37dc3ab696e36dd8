//! What the controller is handed at each sample: one value, of the kind its
//! measurement mode reads.
//!
//! A master builds one [`Measurement`] from the sensors the plant carries
//! and hands it over through one call (`BalanceController::set_measurement`
//! in process, the inputs of [`MeasurementMode::inputs`] through an FMU).

use crate::array::ImuArrayMeasurement;
use crate::interface::IMU_ARRAY_INPUTS;
use crate::model::{ImuOdometryMeasurement, MeasurementMode, StateMeasurement};

/// One sample of what the controller measures with.
// The array's readings are the large variant; a measurement is built on the
// stack once a sample and handed over by reference, never stored in bulk, so
// a box would only add an allocation per sample.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measurement {
    /// The paper's direct-state sensor: the three states, noisy.
    DirectStates(StateMeasurement),
    /// A body IMU's pitch and pitch rate and tread odometry, which the
    /// controller turns into the states.
    ImuOdometry(ImuOdometryMeasurement),
    /// An IMU array's raw readings and tread odometry, which the controller
    /// fuses, tests and filters.
    ImuArray(ImuArrayMeasurement),
}

impl Measurement {
    /// The mode whose inputs carry it.
    pub fn mode(&self) -> MeasurementMode {
        match self {
            Measurement::DirectStates(_) => MeasurementMode::DirectStates,
            Measurement::ImuOdometry(_) => MeasurementMode::ImuOdometry,
            Measurement::ImuArray(_) => MeasurementMode::ImuArray,
        }
    }

    /// Its values in the order of [`MeasurementMode::inputs`].
    pub fn values(&self) -> InputValues {
        let mut v = InputValues { values: [0.0; IMU_ARRAY_INPUTS.len()], len: 0 };
        let mut put = |x: &[f64]| {
            v.values[..x.len()].copy_from_slice(x);
            v.len = x.len();
        };
        match self {
            Measurement::DirectStates(y) => put(&y.to_array()),
            Measurement::ImuOdometry(m) => put(&m.to_array()),
            Measurement::ImuArray(m) => put(&m.to_array()),
        }
        v
    }

    /// The measurement of `mode` whose inputs hold `values`, in the order
    /// of [`MeasurementMode::inputs`]; `None` when there are not as many.
    pub fn from_values(mode: MeasurementMode, values: &[f64]) -> Option<Self> {
        if values.len() != mode.inputs().len() {
            return None;
        }
        Some(match mode {
            MeasurementMode::DirectStates => {
                Measurement::DirectStates(StateMeasurement::new(values[0], values[1], values[2]))
            }
            MeasurementMode::ImuOdometry => Measurement::ImuOdometry(ImuOdometryMeasurement {
                pitch_rad: values[0],
                pitch_rate_rad_per_s: values[1],
                tread_position_m: values[2],
                tread_speed_m_per_s: values[3],
            }),
            MeasurementMode::ImuArray => {
                Measurement::ImuArray(ImuArrayMeasurement::from_array(values.try_into().ok()?))
            }
        })
    }
}

impl From<StateMeasurement> for Measurement {
    fn from(y: StateMeasurement) -> Self {
        Measurement::DirectStates(y)
    }
}

impl From<ImuOdometryMeasurement> for Measurement {
    fn from(m: ImuOdometryMeasurement) -> Self {
        Measurement::ImuOdometry(m)
    }
}

impl From<ImuArrayMeasurement> for Measurement {
    fn from(m: ImuArrayMeasurement) -> Self {
        Measurement::ImuArray(m)
    }
}

/// A measurement's input values, on the stack (a master sets them every
/// sample).
#[derive(Debug, Clone, Copy)]
pub struct InputValues {
    values: [f64; IMU_ARRAY_INPUTS.len()],
    len: usize,
}

impl std::ops::Deref for InputValues {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_round_trips_through_its_modes_inputs() {
        let mut array = ImuArrayMeasurement { tread_position_m: 0.5, tread_speed_m_per_s: -0.25, ..Default::default() };
        array.gyro_rad_per_s[2] = [1.0, 2.0, 3.0];
        array.accel_m_per_s2[5] = [4.0, 5.0, 6.0];
        let all = [
            Measurement::from(StateMeasurement::new(0.1, 0.2, 0.3)),
            Measurement::from(ImuOdometryMeasurement {
                pitch_rad: 0.1,
                pitch_rate_rad_per_s: 0.2,
                tread_position_m: 0.3,
                tread_speed_m_per_s: 0.4,
            }),
            Measurement::from(array),
        ];
        for m in all {
            let v = m.values();
            assert_eq!(v.len(), m.mode().inputs().len());
            assert_eq!(Measurement::from_values(m.mode(), &v), Some(m));
        }
        assert_eq!(Measurement::from_values(MeasurementMode::ImuOdometry, &[0.0; 3]), None);
    }
}
