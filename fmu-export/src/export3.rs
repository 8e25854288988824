//! [`export_fmi3!`](crate::export_fmi3): the 75 `fmi3*` symbols of one model.

/// Defines every function of the FMI 3.0 API (`fmi3Functions.h`, 75 of them) as an
/// `extern "C"` symbol for the model type `$model`, forwarding to [`crate::ffi3`] and
/// [`crate::ffi2`]. Functions the model does not support log why and return
/// `fmi3Error`. The list is checked against the shared FMI 3.0 vocabulary at compile
/// time (`fmi3::assert_exports`), so a missing function or a wrong signature does not
/// build.
///
/// Invoke it once, in the crate that builds the model's FMI 3.0 shared library, and
/// in no crate that also exports FMI 2.0: each binary exports only its own standard.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::__fmi3_no_values! {
            $model;
            fmi3GetFloat32, fmi3SetFloat32: $crate::fmi3::ffi::fmi3Float32, "Float32";
            fmi3GetInt8, fmi3SetInt8: $crate::fmi3::ffi::fmi3Int8, "Int8";
            fmi3GetUInt8, fmi3SetUInt8: $crate::fmi3::ffi::fmi3UInt8, "UInt8";
            fmi3GetInt16, fmi3SetInt16: $crate::fmi3::ffi::fmi3Int16, "Int16";
            fmi3GetUInt16, fmi3SetUInt16: $crate::fmi3::ffi::fmi3UInt16, "UInt16";
            fmi3GetUInt32, fmi3SetUInt32: $crate::fmi3::ffi::fmi3UInt32, "UInt32";
            fmi3GetInt64, fmi3SetInt64: $crate::fmi3::ffi::fmi3Int64, "Int64";
            fmi3GetUInt64, fmi3SetUInt64: $crate::fmi3::ffi::fmi3UInt64, "UInt64";
            fmi3GetString, fmi3SetString: $crate::fmi3::ffi::fmi3String, "String";
        }

        /// `fmi3GetVersion`.
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
            $crate::ffi3::get_version()
        }

        /// `fmi3InstantiateScheduledExecution`: refused (no Scheduled Execution interface).
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
            instance_name: $crate::fmi3::ffi::fmi3String,
            instantiation_token: $crate::fmi3::ffi::fmi3String,
            resource_path: $crate::fmi3::ffi::fmi3String,
            visible: $crate::fmi3::ffi::fmi3Boolean,
            logging_on: $crate::fmi3::ffi::fmi3Boolean,
            environment: $crate::fmi3::ffi::fmi3InstanceEnvironment,
            log_message: Option<$crate::fmi3::ffi::fmi3LogMessageCallback>,
            clock_update: Option<$crate::fmi3::ffi::fmi3ClockUpdateCallback>,
            lock_preemption: Option<$crate::fmi3::ffi::fmi3LockPreemptionCallback>,
            unlock_preemption: Option<$crate::fmi3::ffi::fmi3UnlockPreemptionCallback>,
        ) -> $crate::fmi3::ffi::fmi3Instance {
            unsafe {
                $crate::ffi3::instantiate_scheduled_execution::<$model>(
                    instance_name,
                    instantiation_token,
                    resource_path,
                    visible,
                    logging_on,
                    environment,
                    log_message,
                    clock_update,
                    lock_preemption,
                    unlock_preemption,
                )
            }
        }

        /// `fmi3FreeInstance`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3FreeInstance(c: $crate::fmi3::ffi::fmi3Instance) {
            unsafe { $crate::ffi2::free_instance::<$model>(c) }
        }

        /// `fmi3EvaluateDiscreteStates`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(
            c: $crate::fmi3::ffi::fmi3Instance,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi3::evaluate_discrete_states(c) }
        }

        /// `fmi3GetFloat64`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetFloat64(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::fmi3::ffi::fmi3Float64,
            n_values: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi3::get_float64::<$model>(c, vr, nvr, values, n_values) }
        }

        /// `fmi3GetBinary`: the model has no Binary variables.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetBinary(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            nvr: usize,
            _value_sizes: *mut usize,
            _values: *mut $crate::fmi3::ffi::fmi3Binary,
            _n_values: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::no_values::<$model>(
                    c,
                    $crate::Function::GetOther("fmi3GetBinary"),
                    "Binary",
                    vr,
                    nvr,
                )
            }
        }

        /// `fmi3SetBinary`: the model has no Binary variables.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetBinary(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            nvr: usize,
            _value_sizes: *const usize,
            _values: *const $crate::fmi3::ffi::fmi3Binary,
            _n_values: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::no_values::<$model>(
                    c,
                    $crate::Function::SetOther("fmi3SetBinary"),
                    "Binary",
                    vr,
                    nvr,
                )
            }
        }

        /// `fmi3GetClock`: the model has no clocks.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetClock(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            nvr: usize,
            _values: *mut $crate::fmi3::ffi::fmi3Clock,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::no_values::<$model>(
                    c,
                    $crate::Function::GetOther("fmi3GetClock"),
                    "Clock",
                    vr,
                    nvr,
                )
            }
        }

        /// `fmi3SetClock`: the model has no clocks.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetClock(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            nvr: usize,
            _values: *const $crate::fmi3::ffi::fmi3Clock,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::no_values::<$model>(
                    c,
                    $crate::Function::SetOther("fmi3SetClock"),
                    "Clock",
                    vr,
                    nvr,
                )
            }
        }

        /// `fmi3SerializeFMUState`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SerializeFMUState(
            c: $crate::fmi3::ffi::fmi3Instance,
            state: $crate::fmi3::ffi::fmi3FMUState,
            bytes: *mut $crate::fmi3::ffi::fmi3Byte,
            size: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi2::serialize_fmu_state::<$model>(c, state, bytes.cast(), size) }
        }

        /// `fmi3DeserializeFMUState`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3DeserializeFMUState(
            c: $crate::fmi3::ffi::fmi3Instance,
            bytes: *const $crate::fmi3::ffi::fmi3Byte,
            size: usize,
            state: *mut $crate::fmi3::ffi::fmi3FMUState,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi2::deserialize_fmu_state::<$model>(c, bytes.cast(), size, state) }
        }

        /// `fmi3GetContinuousStateDerivatives`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
            c: $crate::fmi3::ffi::fmi3Instance,
            values: *mut $crate::fmi3::ffi::fmi3Float64,
            n: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi2::get_state_vector::<$model>(
                    c,
                    $crate::Function::GetDerivatives,
                    values,
                    n,
                )
            }
        }

        /// `fmi3GetContinuousStates`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetContinuousStates(
            c: $crate::fmi3::ffi::fmi3Instance,
            values: *mut $crate::fmi3::ffi::fmi3Float64,
            n: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi2::get_state_vector::<$model>(
                    c,
                    $crate::Function::GetContinuousStates,
                    values,
                    n,
                )
            }
        }

        /// `fmi3GetNominalsOfContinuousStates`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
            c: $crate::fmi3::ffi::fmi3Instance,
            values: *mut $crate::fmi3::ffi::fmi3Float64,
            n: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi2::get_state_vector::<$model>(
                    c,
                    $crate::Function::GetNominalsOfContinuousStates,
                    values,
                    n,
                )
            }
        }

        /// `fmi3GetNumberOfEventIndicators`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
            c: $crate::fmi3::ffi::fmi3Instance,
            n: *mut usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::get_count::<$model>(
                    c,
                    $crate::Function::GetNumberOfEventIndicators,
                    n,
                )
            }
        }

        /// `fmi3GetNumberOfContinuousStates`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
            c: $crate::fmi3::ffi::fmi3Instance,
            n: *mut usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::get_count::<$model>(
                    c,
                    $crate::Function::GetNumberOfContinuousStates,
                    n,
                )
            }
        }

        $crate::__fmi3_forward! {
            $model;
            fmi3SetDebugLogging(
                c: $crate::fmi3::ffi::fmi3Instance,
                logging_on: $crate::fmi3::ffi::fmi3Boolean,
                n_categories: usize,
                categories: *const $crate::fmi3::ffi::fmi3String
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::set_debug_logging;
            fmi3InstantiateModelExchange(
                instance_name: $crate::fmi3::ffi::fmi3String,
                instantiation_token: $crate::fmi3::ffi::fmi3String,
                resource_path: $crate::fmi3::ffi::fmi3String,
                visible: $crate::fmi3::ffi::fmi3Boolean,
                logging_on: $crate::fmi3::ffi::fmi3Boolean,
                environment: $crate::fmi3::ffi::fmi3InstanceEnvironment,
                log_message: Option<$crate::fmi3::ffi::fmi3LogMessageCallback>
            ) -> $crate::fmi3::ffi::fmi3Instance => ffi3::instantiate_model_exchange;
            fmi3InstantiateCoSimulation(
                instance_name: $crate::fmi3::ffi::fmi3String,
                instantiation_token: $crate::fmi3::ffi::fmi3String,
                resource_path: $crate::fmi3::ffi::fmi3String,
                visible: $crate::fmi3::ffi::fmi3Boolean,
                logging_on: $crate::fmi3::ffi::fmi3Boolean,
                event_mode_used: $crate::fmi3::ffi::fmi3Boolean,
                early_return_allowed: $crate::fmi3::ffi::fmi3Boolean,
                required_intermediate_variables: *const $crate::fmi3::ffi::fmi3ValueReference,
                n_required_intermediate_variables: usize,
                environment: $crate::fmi3::ffi::fmi3InstanceEnvironment,
                log_message: Option<$crate::fmi3::ffi::fmi3LogMessageCallback>,
                intermediate_update: Option<$crate::fmi3::ffi::fmi3IntermediateUpdateCallback>
            ) -> $crate::fmi3::ffi::fmi3Instance => ffi3::instantiate_co_simulation;
            fmi3EnterInitializationMode(
                c: $crate::fmi3::ffi::fmi3Instance,
                tolerance_defined: $crate::fmi3::ffi::fmi3Boolean,
                tolerance: $crate::fmi3::ffi::fmi3Float64,
                start_time: $crate::fmi3::ffi::fmi3Float64,
                stop_time_defined: $crate::fmi3::ffi::fmi3Boolean,
                stop_time: $crate::fmi3::ffi::fmi3Float64
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::enter_initialization_mode;
            fmi3ExitInitializationMode(
                c: $crate::fmi3::ffi::fmi3Instance
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::exit_initialization_mode;
            fmi3EnterEventMode(
                c: $crate::fmi3::ffi::fmi3Instance
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::enter_event_mode;
            fmi3Terminate(
                c: $crate::fmi3::ffi::fmi3Instance
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::terminate;
            fmi3Reset(
                c: $crate::fmi3::ffi::fmi3Instance
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::reset;
            fmi3EnterContinuousTimeMode(
                c: $crate::fmi3::ffi::fmi3Instance
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::enter_continuous_time_mode;
            fmi3EnterStepMode(
                c: $crate::fmi3::ffi::fmi3Instance
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::enter_step_mode;
            fmi3GetInt32(
                c: $crate::fmi3::ffi::fmi3Instance,
                vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                nvr: usize,
                values: *mut $crate::fmi3::ffi::fmi3Int32,
                n_values: usize
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::get_int32;
            fmi3GetBoolean(
                c: $crate::fmi3::ffi::fmi3Instance,
                vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                nvr: usize,
                values: *mut $crate::fmi3::ffi::fmi3Boolean,
                n_values: usize
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::get_boolean;
            fmi3SetFloat64(
                c: $crate::fmi3::ffi::fmi3Instance,
                vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                nvr: usize,
                values: *const $crate::fmi3::ffi::fmi3Float64,
                n_values: usize
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::set_float64;
            fmi3SetInt32(
                c: $crate::fmi3::ffi::fmi3Instance,
                vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                nvr: usize,
                values: *const $crate::fmi3::ffi::fmi3Int32,
                n_values: usize
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::set_int32;
            fmi3SetBoolean(
                c: $crate::fmi3::ffi::fmi3Instance,
                vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                nvr: usize,
                values: *const $crate::fmi3::ffi::fmi3Boolean,
                n_values: usize
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::set_boolean;
            fmi3GetFMUState(
                c: $crate::fmi3::ffi::fmi3Instance,
                state: *mut $crate::fmi3::ffi::fmi3FMUState
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::get_fmu_state;
            fmi3SetFMUState(
                c: $crate::fmi3::ffi::fmi3Instance,
                state: $crate::fmi3::ffi::fmi3FMUState
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::set_fmu_state;
            fmi3FreeFMUState(
                c: $crate::fmi3::ffi::fmi3Instance,
                state: *mut $crate::fmi3::ffi::fmi3FMUState
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::free_fmu_state;
            fmi3SerializedFMUStateSize(
                c: $crate::fmi3::ffi::fmi3Instance,
                state: $crate::fmi3::ffi::fmi3FMUState,
                size: *mut usize
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::serialized_fmu_state_size;
            fmi3GetDirectionalDerivative(
                c: $crate::fmi3::ffi::fmi3Instance,
                unknowns: *const $crate::fmi3::ffi::fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const $crate::fmi3::ffi::fmi3ValueReference,
                n_knowns: usize,
                seed: *const $crate::fmi3::ffi::fmi3Float64,
                n_seed: usize,
                sensitivity: *mut $crate::fmi3::ffi::fmi3Float64,
                n_sensitivity: usize
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::get_directional_derivative;
            fmi3GetAdjointDerivative(
                c: $crate::fmi3::ffi::fmi3Instance,
                unknowns: *const $crate::fmi3::ffi::fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const $crate::fmi3::ffi::fmi3ValueReference,
                n_knowns: usize,
                seed: *const $crate::fmi3::ffi::fmi3Float64,
                n_seed: usize,
                sensitivity: *mut $crate::fmi3::ffi::fmi3Float64,
                n_sensitivity: usize
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::get_adjoint_derivative;
            fmi3UpdateDiscreteStates(
                c: $crate::fmi3::ffi::fmi3Instance,
                discrete_states_need_update: *mut $crate::fmi3::ffi::fmi3Boolean,
                terminate_simulation: *mut $crate::fmi3::ffi::fmi3Boolean,
                nominals_changed: *mut $crate::fmi3::ffi::fmi3Boolean,
                values_changed: *mut $crate::fmi3::ffi::fmi3Boolean,
                next_event_time_defined: *mut $crate::fmi3::ffi::fmi3Boolean,
                next_event_time: *mut $crate::fmi3::ffi::fmi3Float64
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::update_discrete_states;
            fmi3CompletedIntegratorStep(
                c: $crate::fmi3::ffi::fmi3Instance,
                no_set_fmu_state_prior_to_current_point: $crate::fmi3::ffi::fmi3Boolean,
                enter_event_mode: *mut $crate::fmi3::ffi::fmi3Boolean,
                terminate_simulation: *mut $crate::fmi3::ffi::fmi3Boolean
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::completed_integrator_step;
            fmi3SetTime(
                c: $crate::fmi3::ffi::fmi3Instance,
                time: $crate::fmi3::ffi::fmi3Float64
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::set_time;
            fmi3SetContinuousStates(
                c: $crate::fmi3::ffi::fmi3Instance,
                x: *const $crate::fmi3::ffi::fmi3Float64,
                nx: usize
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::set_continuous_states;
            fmi3GetEventIndicators(
                c: $crate::fmi3::ffi::fmi3Instance,
                values: *mut $crate::fmi3::ffi::fmi3Float64,
                n: usize
            ) -> $crate::fmi3::ffi::fmi3Status => ffi2::get_event_indicators;
            fmi3DoStep(
                c: $crate::fmi3::ffi::fmi3Instance,
                current_communication_point: $crate::fmi3::ffi::fmi3Float64,
                communication_step_size: $crate::fmi3::ffi::fmi3Float64,
                no_set_fmu_state_prior_to_current_point: $crate::fmi3::ffi::fmi3Boolean,
                event_handling_needed: *mut $crate::fmi3::ffi::fmi3Boolean,
                terminate_simulation: *mut $crate::fmi3::ffi::fmi3Boolean,
                early_return: *mut $crate::fmi3::ffi::fmi3Boolean,
                last_successful_time: *mut $crate::fmi3::ffi::fmi3Float64
            ) -> $crate::fmi3::ffi::fmi3Status => ffi3::do_step;
        }

        $crate::__fmi3_unsupported! {
            $model;
            fmi3EnterConfigurationMode(
                c: $crate::fmi3::ffi::fmi3Instance
            ) => "the model has no structural parameters";
            fmi3ExitConfigurationMode(
                c: $crate::fmi3::ffi::fmi3Instance
            ) => "the model has no structural parameters";
            fmi3GetNumberOfVariableDependencies(
                c: $crate::fmi3::ffi::fmi3Instance,
                _value_reference: $crate::fmi3::ffi::fmi3ValueReference,
                _n_dependencies: *mut usize
            ) => "the dependencies are declared in the <ModelStructure> of modelDescription.xml";
            fmi3GetVariableDependencies(
                c: $crate::fmi3::ffi::fmi3Instance,
                _dependent: $crate::fmi3::ffi::fmi3ValueReference,
                _element_indices_of_dependent: *mut usize,
                _independents: *mut $crate::fmi3::ffi::fmi3ValueReference,
                _element_indices_of_independents: *mut usize,
                _dependency_kinds: *mut $crate::fmi3::ffi::fmi3DependencyKind,
                _n_dependencies: usize
            ) => "the dependencies are declared in the <ModelStructure> of modelDescription.xml";
            fmi3GetIntervalDecimal(
                c: $crate::fmi3::ffi::fmi3Instance,
                _vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                _nvr: usize,
                _intervals: *mut $crate::fmi3::ffi::fmi3Float64,
                _qualifiers: *mut $crate::fmi3::ffi::fmi3IntervalQualifier
            ) => "the model has no clocks";
            fmi3GetIntervalFraction(
                c: $crate::fmi3::ffi::fmi3Instance,
                _vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                _nvr: usize,
                _counters: *mut $crate::fmi3::ffi::fmi3UInt64,
                _resolutions: *mut $crate::fmi3::ffi::fmi3UInt64,
                _qualifiers: *mut $crate::fmi3::ffi::fmi3IntervalQualifier
            ) => "the model has no clocks";
            fmi3GetShiftDecimal(
                c: $crate::fmi3::ffi::fmi3Instance,
                _vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                _nvr: usize,
                _shifts: *mut $crate::fmi3::ffi::fmi3Float64
            ) => "the model has no clocks";
            fmi3GetShiftFraction(
                c: $crate::fmi3::ffi::fmi3Instance,
                _vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                _nvr: usize,
                _counters: *mut $crate::fmi3::ffi::fmi3UInt64,
                _resolutions: *mut $crate::fmi3::ffi::fmi3UInt64
            ) => "the model has no clocks";
            fmi3SetIntervalDecimal(
                c: $crate::fmi3::ffi::fmi3Instance,
                _vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                _nvr: usize,
                _intervals: *const $crate::fmi3::ffi::fmi3Float64
            ) => "the model has no clocks";
            fmi3SetIntervalFraction(
                c: $crate::fmi3::ffi::fmi3Instance,
                _vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                _nvr: usize,
                _counters: *const $crate::fmi3::ffi::fmi3UInt64,
                _resolutions: *const $crate::fmi3::ffi::fmi3UInt64
            ) => "the model has no clocks";
            fmi3SetShiftDecimal(
                c: $crate::fmi3::ffi::fmi3Instance,
                _vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                _nvr: usize,
                _shifts: *const $crate::fmi3::ffi::fmi3Float64
            ) => "the model has no clocks";
            fmi3SetShiftFraction(
                c: $crate::fmi3::ffi::fmi3Instance,
                _vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                _nvr: usize,
                _counters: *const $crate::fmi3::ffi::fmi3UInt64,
                _resolutions: *const $crate::fmi3::ffi::fmi3UInt64
            ) => "the model has no clocks";
            fmi3GetOutputDerivatives(
                c: $crate::fmi3::ffi::fmi3Instance,
                _vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                _nvr: usize,
                _orders: *const $crate::fmi3::ffi::fmi3Int32,
                _values: *mut $crate::fmi3::ffi::fmi3Float64,
                _n_values: usize
            ) => "maxOutputDerivativeOrder is 0";
            fmi3ActivateModelPartition(
                c: $crate::fmi3::ffi::fmi3Instance,
                _clock_reference: $crate::fmi3::ffi::fmi3ValueReference,
                _activation_time: $crate::fmi3::ffi::fmi3Float64
            ) => "the model has no Scheduled Execution interface";
        }

        $crate::fmi3::fmi3_functions!($crate::fmi3::assert_exports);
    };
}

/// Getters and setters of the types these models have no variables of, for
/// [`export_fmi3!`](crate::export_fmi3).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_no_values {
    ($model:ty; $($get:ident, $set:ident: $t:ty, $name:literal;)*) => {
        $(
            #[doc = concat!("`", stringify!($get), "`: the model has no ", $name, " variables.")]
            ///
            /// # Safety
            /// Arguments as the FMI 3.0 standard defines them.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $get(
                c: $crate::fmi3::ffi::fmi3Instance,
                vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                nvr: usize,
                _values: *mut $t,
                _n_values: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                unsafe {
                    $crate::ffi3::no_values::<$model>(
                        c,
                        $crate::Function::GetOther(stringify!($get)),
                        $name,
                        vr,
                        nvr,
                    )
                }
            }

            #[doc = concat!("`", stringify!($set), "`: the model has no ", $name, " variables.")]
            ///
            /// # Safety
            /// Arguments as the FMI 3.0 standard defines them.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $set(
                c: $crate::fmi3::ffi::fmi3Instance,
                vr: *const $crate::fmi3::ffi::fmi3ValueReference,
                nvr: usize,
                _values: *const $t,
                _n_values: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                unsafe {
                    $crate::ffi3::no_values::<$model>(
                        c,
                        $crate::Function::SetOther(stringify!($set)),
                        $name,
                        vr,
                        nvr,
                    )
                }
            }
        )*
    };
}

/// The functions of what the models do not have, for
/// [`export_fmi3!`](crate::export_fmi3): each logs why and returns `fmi3Error`.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_unsupported {
    ($model:ty; $($name:ident($instance:ident: $it:ty $(, $arg:ident: $t:ty)*) => $why:literal;)*) => {
        $(
            #[doc = concat!("`", stringify!($name), "`: not supported (", $why, ").")]
            ///
            /// # Safety
            /// Arguments as the FMI 3.0 standard defines them.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($instance: $it $(, $arg: $t)*) -> $crate::fmi3::ffi::fmi3Status {
                unsafe { $crate::ffi3::unsupported::<$model>($instance, stringify!($name), $why) }
            }
        )*
    };
}

/// The functions that forward their arguments unchanged to a generic body in
/// [`crate::ffi2`] or [`crate::ffi3`], for [`export_fmi3!`](crate::export_fmi3).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_forward {
    ($model:ty; $($name:ident($($arg:ident: $t:ty),*) -> $ret:ty => $module:ident::$body:ident;)*) => {
        $(
            #[doc = concat!("`", stringify!($name), "`.")]
            ///
            /// # Safety
            /// Arguments as the FMI 3.0 standard defines them.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($($arg: $t),*) -> $ret {
                unsafe { $crate::$module::$body::<$model>($($arg),*) }
            }
        )*
    };
}
