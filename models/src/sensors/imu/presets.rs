//! Error-model presets: the Xsens MT-i the redundant-IMU paper identified by
//! Allan variance (its Table 3), the robot-balance paper's MicroStrain
//! 3DM-GX1, and an ideal IMU.

use super::error_model::{AxisErrors, BiasInstability, TriadErrors};
use crate::STANDARD_GRAVITY_M_PER_S2;

/// A whole IMU: its gyro triad (rad/s) and accelerometer triad (m/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ImuErrors {
    pub gyro: TriadErrors,
    pub accel: TriadErrors,
}

/// The named presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Preset {
    XsensMti,
    Gx1,
    Ideal,
}

const DEG: f64 = std::f64::consts::PI / 180.0;

impl Preset {
    /// An `[imu]` without a preset: the robot-balance paper's sensor.
    pub const DEFAULT: Preset = Preset::Gx1;

    pub const ALL: [Preset; 3] = [Preset::XsensMti, Preset::Gx1, Preset::Ideal];

    /// The name scenarios use.
    pub fn name(self) -> &'static str {
        match self {
            Preset::XsensMti => "xsens-mti",
            Preset::Gx1 => "3dm-gx1",
            Preset::Ideal => "ideal",
        }
    }

    pub fn from_name(name: &str) -> Option<Preset> {
        Preset::ALL.into_iter().find(|p| p.name() == name)
    }

    pub fn errors(self) -> ImuErrors {
        match self {
            Preset::Ideal => ImuErrors::default(),
            Preset::XsensMti => xsens_mti(),
            Preset::Gx1 => gx1(),
        }
    }
}

impl paramtable::ParamEnum for Preset {
    const DEF: &'static paramtable::EnumDef = &paramtable::EnumDef {
        name: "ImuPreset",
        doc: "An IMU's error model ([imu] preset)",
        items: &[
            ("xsens-mti", 1, "Xsens MT-i, Allan-variance figures of the redundant-IMU paper's Table 3"),
            ("3dm-gx1", 2, "MicroStrain 3DM-GX1, the robot-balance paper's sensor"),
            ("ideal", 3, "No errors"),
        ],
    };
    const ALL: &'static [Self] = &Preset::ALL;
}

/// Table 3 of the redundant-IMU paper (§5.6): white noise, bias instability
/// (σ, T_BI) and random walk from Allan variance, per axis; the range,
/// bandwidth and 16-bit resolution of the MT-i datasheet.
fn xsens_mti() -> ImuErrors {
    let gyro_axis = AxisErrors {
        white_noise_density: 4.3e-2 * DEG,
        bias_instability: Some(BiasInstability { sigma: 2.1e-3 * DEG, period_s: 60.0 }),
        bias_random_walk_per_sqrt_s: 1.1e-5 * DEG,
        ..Default::default()
    };
    let accel = |wn: f64, t_bi: f64, bi: f64, rw: f64| AxisErrors {
        white_noise_density: wn,
        bias_instability: Some(BiasInstability { sigma: bi, period_s: t_bi }),
        bias_random_walk_per_sqrt_s: rw,
        ..Default::default()
    };
    let gyro_range = 300.0 * DEG;
    let accel_range = 50.0;
    ImuErrors {
        gyro: TriadErrors {
            axes: [gyro_axis; 3],
            bandwidth_hz: 40.0,
            range: gyro_range,
            quantization_lsb: 2.0 * gyro_range / 65536.0,
            ..Default::default()
        },
        accel: TriadErrors {
            axes: [
                accel(7.2e-3, 0.6, 2.2e-3, 7.5e-6),
                accel(1.3e-3, 9.0, 1.2e-4, 1.3e-6),
                accel(2.1e-3, 35.0, 2.0e-4, 0.0),
            ],
            bandwidth_hz: 30.0,
            range: accel_range,
            quantization_lsb: 2.0 * accel_range / 65536.0,
            ..Default::default()
        },
    }
}

/// The MicroStrain 3DM-GX1 of the robot-balance paper: ±5 g accelerometers,
/// 100 Hz bandwidth, 16-bit converter, ≈0.7 °/s and ≈4 mg of noise at full
/// bandwidth, from its datasheet. The gyro range is calibrated, not the
/// datasheet's ±300 °/s: the falling link passes 680 °/s, and clipping at
/// 480 °/s loses the ≈10.9° that the attitude output then shows after the
/// strike (Table 1: 9.66–12.46°); at 300 °/s it would lose 33°.
fn gx1() -> ImuErrors {
    let gyro_range = 480.0 * DEG;
    let accel_range = 5.0 * STANDARD_GRAVITY_M_PER_S2;
    let gyro_axis = AxisErrors {
        white_noise_density: 0.07 * DEG,
        bias_instability: Some(BiasInstability { sigma: 0.02 * DEG, period_s: 100.0 }),
        ..Default::default()
    };
    // A ±1.6 % scale mismatch between the x and y accelerometers tilts the
    // static attitude by 0.016·sin 2θ rad: the 1.85° systematic span the
    // paper measured over −90…90° (§4.1).
    let accel_axis = |scale: f64| AxisErrors { white_noise_density: 4e-3, scale_constant: scale, ..Default::default() };
    ImuErrors {
        gyro: TriadErrors {
            axes: [gyro_axis; 3],
            bandwidth_hz: 100.0,
            range: gyro_range,
            quantization_lsb: 2.0 * gyro_range / 65536.0,
            ..Default::default()
        },
        accel: TriadErrors {
            axes: [accel_axis(0.016), accel_axis(-0.016), accel_axis(0.0)],
            bandwidth_hz: 100.0,
            range: accel_range,
            quantization_lsb: 2.0 * accel_range / 65536.0,
            ..Default::default()
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_by_name_and_valid() {
        for p in Preset::ALL {
            assert_eq!(paramtable::ParamEnum::name(p), p.name(), "the enumeration names the preset as scenarios do");
        }
        for p in Preset::ALL {
            assert_eq!(Preset::from_name(p.name()), Some(p));
            let e = p.errors();
            e.gyro.validate().unwrap();
            e.accel.validate().unwrap();
        }
        assert_eq!(Preset::from_name("mpu-6050"), None);
        assert_eq!(Preset::Ideal.errors(), ImuErrors::default());
    }

    #[test]
    fn xsens_carries_table_3() {
        let e = Preset::XsensMti.errors();
        assert!((e.gyro.axes[0].white_noise_density / DEG - 4.3e-2).abs() < 1e-15);
        assert_eq!(e.accel.axes[1].bias_instability.unwrap().period_s, 9.0);
        assert_eq!(e.accel.axes[2].bias_random_walk_per_sqrt_s, 0.0);
    }
}
