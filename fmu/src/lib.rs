//! The estimation and balance controller as an FMI 2.0 and FMI 3.0
//! Co-Simulation FMU.
//!
//! - [`fmi2`]: generic FMI 2.0 plumbing, shared by every model here.
//! - [`fmi3`]: FMI 3.0's C API, state machine and modelDescription on the
//!   same plumbing; each library serves both standards.
//! - [`balance`]: the `BalanceController` model and its variable table,
//!   wrapping [`controllers::BalanceController`], the very type the testbed
//!   runs in process.
//! - [`passthrough`]: a model with the same inputs and outputs that computes
//!   nothing, the peer of the FMU benchmark.
//! - [`bear_plant`]: the `BearPlant` model, the testbed's Rapier BEAR and
//!   its sensors, so that another master can close the loop.
//! - [`pendulum_rig`]: the `PendulumRig` model, the testbed's Rapier
//!   pendulum test bed, its encoder and IMU, on a schedule.
//!
//! The shared libraries are built by the `fmu/BalanceController`,
//! `fmu/PassThrough` and `fmu/BearPlant` crates, each one line of
//! [`fmi2_exports!`].

pub mod balance;
#[cfg(feature = "plants")]
pub mod bear_plant;
pub mod fmi2;
pub mod fmi3;
pub mod passthrough;
#[cfg(feature = "plants")]
pub mod pendulum_rig;
#[cfg(feature = "plants")]
mod plant;

/// The exports of both libraries checked against the FMI headers' function
/// types as `fmi-sys` generates them with bindgen.
#[cfg(test)]
mod abi {
    use fmi_sys::fmi2 as h;

    crate::fmi2_exports!(crate::passthrough::PassThroughModel);
    use fmi2_c_api::*;

    const _: h::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
    const _: h::fmi2GetVersionTYPE = Some(fmi2GetVersion);
    const _: h::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
    const _: h::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
    const _: h::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
    const _: h::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
    const _: h::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
    const _: h::fmi2TerminateTYPE = Some(fmi2Terminate);
    const _: h::fmi2ResetTYPE = Some(fmi2Reset);
    const _: h::fmi2GetRealTYPE = Some(fmi2GetReal);
    const _: h::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
    const _: h::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
    const _: h::fmi2GetStringTYPE = Some(fmi2GetString);
    const _: h::fmi2SetRealTYPE = Some(fmi2SetReal);
    const _: h::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
    const _: h::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
    const _: h::fmi2SetStringTYPE = Some(fmi2SetString);
    const _: h::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
    const _: h::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
    const _: h::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
    const _: h::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
    const _: h::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
    const _: h::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
    const _: h::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
    const _: h::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
    const _: h::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
    const _: h::fmi2DoStepTYPE = Some(fmi2DoStep);
    const _: h::fmi2CancelStepTYPE = Some(fmi2CancelStep);
    const _: h::fmi2GetStatusTYPE = Some(fmi2GetStatus);
    const _: h::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
    const _: h::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
    const _: h::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
    const _: h::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);

    #[test]
    fn instantiate_and_the_callbacks_struct_match_the_header() {
        use crate::fmi2::ffi;
        use std::mem::{align_of, offset_of, size_of};
        // fmi2Instantiate differs only in naming its own callbacks struct;
        // the two structs must be laid out alike.
        let _: unsafe extern "C" fn(
            ffi::fmi2String,
            ffi::fmi2Type,
            ffi::fmi2String,
            ffi::fmi2String,
            *const ffi::fmi2CallbackFunctions,
            ffi::fmi2Boolean,
            ffi::fmi2Boolean,
        ) -> ffi::fmi2Component = fmi2Instantiate;
        assert_eq!(size_of::<ffi::fmi2CallbackFunctions>(), size_of::<h::fmi2CallbackFunctions>());
        assert_eq!(align_of::<ffi::fmi2CallbackFunctions>(), align_of::<h::fmi2CallbackFunctions>());
        assert_eq!(offset_of!(ffi::fmi2CallbackFunctions, logger), offset_of!(h::fmi2CallbackFunctions, logger));
        assert_eq!(
            offset_of!(ffi::fmi2CallbackFunctions, componentEnvironment),
            offset_of!(h::fmi2CallbackFunctions, componentEnvironment)
        );
        assert_eq!(
            (ffi::fmi2OK, ffi::fmi2Error, ffi::fmi2CoSimulation),
            (h::fmi2Status_fmi2OK, h::fmi2Status_fmi2Error, h::fmi2Type_fmi2CoSimulation)
        );
        assert_eq!(
            (ffi::fmi2LastSuccessfulTime, ffi::fmi2Terminated),
            (h::fmi2StatusKind_fmi2LastSuccessfulTime, h::fmi2StatusKind_fmi2Terminated)
        );
    }
}

/// The FMI 3.0 exports checked against `fmi-sys`'s bindgen types of
/// `fmi3FunctionTypes.h`, all 75.
#[cfg(test)]
mod abi3 {
    use fmi_sys::fmi3 as h;

    crate::fmi3_exports!(crate::passthrough::PassThroughModel);
    use fmi3_c_api::*;

    const _: h::fmi3GetVersionTYPE = Some(fmi3GetVersion);
    const _: h::fmi3SetDebugLoggingTYPE = Some(fmi3SetDebugLogging);
    const _: h::fmi3InstantiateModelExchangeTYPE = Some(fmi3InstantiateModelExchange);
    const _: h::fmi3InstantiateCoSimulationTYPE = Some(fmi3InstantiateCoSimulation);
    const _: h::fmi3InstantiateScheduledExecutionTYPE = Some(fmi3InstantiateScheduledExecution);
    const _: h::fmi3FreeInstanceTYPE = Some(fmi3FreeInstance);
    const _: h::fmi3EnterInitializationModeTYPE = Some(fmi3EnterInitializationMode);
    const _: h::fmi3ExitInitializationModeTYPE = Some(fmi3ExitInitializationMode);
    const _: h::fmi3EnterEventModeTYPE = Some(fmi3EnterEventMode);
    const _: h::fmi3TerminateTYPE = Some(fmi3Terminate);
    const _: h::fmi3ResetTYPE = Some(fmi3Reset);
    const _: h::fmi3GetFloat32TYPE = Some(fmi3GetFloat32);
    const _: h::fmi3GetFloat64TYPE = Some(fmi3GetFloat64);
    const _: h::fmi3GetInt8TYPE = Some(fmi3GetInt8);
    const _: h::fmi3GetUInt8TYPE = Some(fmi3GetUInt8);
    const _: h::fmi3GetInt16TYPE = Some(fmi3GetInt16);
    const _: h::fmi3GetUInt16TYPE = Some(fmi3GetUInt16);
    const _: h::fmi3GetInt32TYPE = Some(fmi3GetInt32);
    const _: h::fmi3GetUInt32TYPE = Some(fmi3GetUInt32);
    const _: h::fmi3GetInt64TYPE = Some(fmi3GetInt64);
    const _: h::fmi3GetUInt64TYPE = Some(fmi3GetUInt64);
    const _: h::fmi3GetBooleanTYPE = Some(fmi3GetBoolean);
    const _: h::fmi3GetStringTYPE = Some(fmi3GetString);
    const _: h::fmi3GetBinaryTYPE = Some(fmi3GetBinary);
    const _: h::fmi3GetClockTYPE = Some(fmi3GetClock);
    const _: h::fmi3SetFloat32TYPE = Some(fmi3SetFloat32);
    const _: h::fmi3SetFloat64TYPE = Some(fmi3SetFloat64);
    const _: h::fmi3SetInt8TYPE = Some(fmi3SetInt8);
    const _: h::fmi3SetUInt8TYPE = Some(fmi3SetUInt8);
    const _: h::fmi3SetInt16TYPE = Some(fmi3SetInt16);
    const _: h::fmi3SetUInt16TYPE = Some(fmi3SetUInt16);
    const _: h::fmi3SetInt32TYPE = Some(fmi3SetInt32);
    const _: h::fmi3SetUInt32TYPE = Some(fmi3SetUInt32);
    const _: h::fmi3SetInt64TYPE = Some(fmi3SetInt64);
    const _: h::fmi3SetUInt64TYPE = Some(fmi3SetUInt64);
    const _: h::fmi3SetBooleanTYPE = Some(fmi3SetBoolean);
    const _: h::fmi3SetStringTYPE = Some(fmi3SetString);
    const _: h::fmi3SetBinaryTYPE = Some(fmi3SetBinary);
    const _: h::fmi3SetClockTYPE = Some(fmi3SetClock);
    const _: h::fmi3GetNumberOfVariableDependenciesTYPE = Some(fmi3GetNumberOfVariableDependencies);
    const _: h::fmi3GetVariableDependenciesTYPE = Some(fmi3GetVariableDependencies);
    const _: h::fmi3GetFMUStateTYPE = Some(fmi3GetFMUState);
    const _: h::fmi3SetFMUStateTYPE = Some(fmi3SetFMUState);
    const _: h::fmi3FreeFMUStateTYPE = Some(fmi3FreeFMUState);
    const _: h::fmi3SerializedFMUStateSizeTYPE = Some(fmi3SerializedFMUStateSize);
    const _: h::fmi3SerializeFMUStateTYPE = Some(fmi3SerializeFMUState);
    const _: h::fmi3DeserializeFMUStateTYPE = Some(fmi3DeserializeFMUState);
    const _: h::fmi3GetDirectionalDerivativeTYPE = Some(fmi3GetDirectionalDerivative);
    const _: h::fmi3GetAdjointDerivativeTYPE = Some(fmi3GetAdjointDerivative);
    const _: h::fmi3EnterConfigurationModeTYPE = Some(fmi3EnterConfigurationMode);
    const _: h::fmi3ExitConfigurationModeTYPE = Some(fmi3ExitConfigurationMode);
    const _: h::fmi3GetIntervalDecimalTYPE = Some(fmi3GetIntervalDecimal);
    const _: h::fmi3GetIntervalFractionTYPE = Some(fmi3GetIntervalFraction);
    const _: h::fmi3GetShiftDecimalTYPE = Some(fmi3GetShiftDecimal);
    const _: h::fmi3GetShiftFractionTYPE = Some(fmi3GetShiftFraction);
    const _: h::fmi3SetIntervalDecimalTYPE = Some(fmi3SetIntervalDecimal);
    const _: h::fmi3SetIntervalFractionTYPE = Some(fmi3SetIntervalFraction);
    const _: h::fmi3SetShiftDecimalTYPE = Some(fmi3SetShiftDecimal);
    const _: h::fmi3SetShiftFractionTYPE = Some(fmi3SetShiftFraction);
    const _: h::fmi3EvaluateDiscreteStatesTYPE = Some(fmi3EvaluateDiscreteStates);
    const _: h::fmi3UpdateDiscreteStatesTYPE = Some(fmi3UpdateDiscreteStates);
    const _: h::fmi3EnterContinuousTimeModeTYPE = Some(fmi3EnterContinuousTimeMode);
    const _: h::fmi3CompletedIntegratorStepTYPE = Some(fmi3CompletedIntegratorStep);
    const _: h::fmi3SetTimeTYPE = Some(fmi3SetTime);
    const _: h::fmi3SetContinuousStatesTYPE = Some(fmi3SetContinuousStates);
    const _: h::fmi3GetContinuousStateDerivativesTYPE = Some(fmi3GetContinuousStateDerivatives);
    const _: h::fmi3GetEventIndicatorsTYPE = Some(fmi3GetEventIndicators);
    const _: h::fmi3GetContinuousStatesTYPE = Some(fmi3GetContinuousStates);
    const _: h::fmi3GetNominalsOfContinuousStatesTYPE = Some(fmi3GetNominalsOfContinuousStates);
    const _: h::fmi3GetNumberOfEventIndicatorsTYPE = Some(fmi3GetNumberOfEventIndicators);
    const _: h::fmi3GetNumberOfContinuousStatesTYPE = Some(fmi3GetNumberOfContinuousStates);
    const _: h::fmi3EnterStepModeTYPE = Some(fmi3EnterStepMode);
    const _: h::fmi3GetOutputDerivativesTYPE = Some(fmi3GetOutputDerivatives);
    const _: h::fmi3DoStepTYPE = Some(fmi3DoStep);
    const _: h::fmi3ActivateModelPartitionTYPE = Some(fmi3ActivateModelPartition);

    #[test]
    fn the_status_numbers_are_the_headers() {
        use crate::fmi3::ffi;
        assert_eq!(
            (ffi::fmi3OK, ffi::fmi3Warning, ffi::fmi3Discard, ffi::fmi3Error, ffi::fmi3Fatal),
            (
                h::fmi3Status_fmi3OK,
                h::fmi3Status_fmi3Warning,
                h::fmi3Status_fmi3Discard,
                h::fmi3Status_fmi3Error,
                h::fmi3Status_fmi3Fatal
            )
        );
    }
}

/// A panic inside a model never crosses the C boundary.
#[cfg(test)]
mod panics {
    use crate::fmi2::exports as x;
    use crate::fmi2::ffi::*;
    use crate::fmi2::{Fmi2Model, ModelInfo, Variable, guid};
    use std::ffi::CString;

    #[derive(Clone, serde::Serialize, serde::Deserialize)]
    struct Panicky;

    static INFO: ModelInfo = ModelInfo {
        model_name: "Panicky",
        model_identifier: "Panicky",
        description: "panics in doStep",
        version: "0",
        author: "",
        default_experiment: (0.0, 1.0, 0.1),
        enum_types: &[],
    };

    impl Fmi2Model for Panicky {
        type Error = std::convert::Infallible;

        fn info() -> &'static ModelInfo {
            &INFO
        }
        fn variables() -> &'static [Variable<Self>] {
            &[]
        }
        fn new() -> Self {
            Panicky
        }
        fn exit_initialization(&mut self, _: f64) -> Result<(), Self::Error> {
            Ok(())
        }
        fn update_calculated(&mut self) -> Result<(), Self::Error> {
            Ok(())
        }
        fn do_step(&mut self, _: f64, _: f64) -> Result<(), Self::Error> {
            panic!("a bug in the model")
        }
    }

    #[test]
    fn a_panicking_step_returns_error_and_leaves_the_instance_in_error() {
        let name = CString::new("p").unwrap();
        let guid = CString::new(guid::<Panicky>()).unwrap();
        let callbacks = fmi2CallbackFunctions::NONE;
        unsafe {
            let c = x::instantiate::<Panicky>(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &callbacks,
                0,
                0,
            );
            assert!(!c.is_null());
            assert_eq!(x::enter_initialization_mode::<Panicky>(c), fmi2OK);
            assert_eq!(x::exit_initialization_mode::<Panicky>(c), fmi2OK);
            assert_eq!(x::do_step::<Panicky>(c, 0.0, 0.1), fmi2Error);
            // The instance is now in the error state: stepping is refused,
            // and so is terminating (FMI 2.0 §2.1.6); a reset starts over
            // and freeing works.
            assert_eq!(x::do_step::<Panicky>(c, 0.0, 0.1), fmi2Error);
            assert_eq!(x::terminate::<Panicky>(c), fmi2Error);
            assert_eq!(x::reset::<Panicky>(c), fmi2OK);
            assert_eq!(x::enter_initialization_mode::<Panicky>(c), fmi2OK);
            x::free_instance::<Panicky>(c);
        }
    }
}
