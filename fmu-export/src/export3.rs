//! [`export_fmi3!`](crate::export_fmi3): the 75 `fmi3*` symbols of one model.

/// Defines every function of the FMI 3.0 API (`fmi3Functions.h`, 75 of them) as an
/// `extern "C"` symbol for the model type `$model`, forwarding to [`crate::ffi3`] and
/// [`crate::ffi`]. Functions the model does not support log why and return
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

        /// `fmi3SetDebugLogging`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetDebugLogging(
            c: $crate::fmi3::ffi::fmi3Instance,
            logging_on: $crate::fmi3::ffi::fmi3Boolean,
            n_categories: usize,
            categories: *const $crate::fmi3::ffi::fmi3String,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::set_debug_logging::<$model>(c, logging_on, n_categories, categories)
            }
        }

        /// `fmi3InstantiateModelExchange`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3InstantiateModelExchange(
            instance_name: $crate::fmi3::ffi::fmi3String,
            instantiation_token: $crate::fmi3::ffi::fmi3String,
            resource_path: $crate::fmi3::ffi::fmi3String,
            visible: $crate::fmi3::ffi::fmi3Boolean,
            logging_on: $crate::fmi3::ffi::fmi3Boolean,
            environment: $crate::fmi3::ffi::fmi3InstanceEnvironment,
            log_message: Option<$crate::fmi3::ffi::fmi3LogMessageCallback>,
        ) -> $crate::fmi3::ffi::fmi3Instance {
            unsafe {
                $crate::ffi3::instantiate_model_exchange::<$model>(
                    instance_name,
                    instantiation_token,
                    resource_path,
                    visible,
                    logging_on,
                    environment,
                    log_message,
                )
            }
        }

        /// `fmi3InstantiateCoSimulation`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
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
            intermediate_update: Option<$crate::fmi3::ffi::fmi3IntermediateUpdateCallback>,
        ) -> $crate::fmi3::ffi::fmi3Instance {
            unsafe {
                $crate::ffi3::instantiate_co_simulation::<$model>(
                    instance_name,
                    instantiation_token,
                    resource_path,
                    visible,
                    logging_on,
                    event_mode_used,
                    early_return_allowed,
                    required_intermediate_variables,
                    n_required_intermediate_variables,
                    environment,
                    log_message,
                    intermediate_update,
                )
            }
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
            unsafe { $crate::ffi::free_instance::<$model>(c) }
        }

        /// `fmi3EnterInitializationMode`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterInitializationMode(
            c: $crate::fmi3::ffi::fmi3Instance,
            tolerance_defined: $crate::fmi3::ffi::fmi3Boolean,
            tolerance: $crate::fmi3::ffi::fmi3Float64,
            start_time: $crate::fmi3::ffi::fmi3Float64,
            stop_time_defined: $crate::fmi3::ffi::fmi3Boolean,
            stop_time: $crate::fmi3::ffi::fmi3Float64,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::enter_initialization_mode::<$model>(
                    c,
                    tolerance_defined,
                    tolerance,
                    start_time,
                    stop_time_defined,
                    stop_time,
                )
            }
        }

        /// `fmi3ExitInitializationMode`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3ExitInitializationMode(
            c: $crate::fmi3::ffi::fmi3Instance,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::exit_initialization_mode::<$model>(c) }
        }

        /// `fmi3EnterEventMode`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterEventMode(
            c: $crate::fmi3::ffi::fmi3Instance,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::enter_event_mode::<$model>(c) }
        }

        /// `fmi3Terminate`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3Terminate(
            c: $crate::fmi3::ffi::fmi3Instance,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::terminate::<$model>(c) }
        }

        /// `fmi3Reset`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3Reset(
            c: $crate::fmi3::ffi::fmi3Instance,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::reset::<$model>(c) }
        }

        /// `fmi3EnterContinuousTimeMode`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(
            c: $crate::fmi3::ffi::fmi3Instance,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::enter_continuous_time_mode::<$model>(c) }
        }

        /// `fmi3EnterStepMode`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterStepMode(
            c: $crate::fmi3::ffi::fmi3Instance,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi3::enter_step_mode::<$model>(c) }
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

        /// `fmi3EnterConfigurationMode`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterConfigurationMode(
            c: $crate::fmi3::ffi::fmi3Instance,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3EnterConfigurationMode",
                    "the model has no structural parameters",
                )
            }
        }

        /// `fmi3ExitConfigurationMode`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3ExitConfigurationMode(
            c: $crate::fmi3::ffi::fmi3Instance,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3ExitConfigurationMode",
                    "the model has no structural parameters",
                )
            }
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

        /// `fmi3GetInt32`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetInt32(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::fmi3::ffi::fmi3Int32,
            n_values: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi3::get_int32::<$model>(c, vr, nvr, values, n_values) }
        }

        /// `fmi3GetBoolean`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetBoolean(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::fmi3::ffi::fmi3Boolean,
            n_values: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi3::get_boolean::<$model>(c, vr, nvr, values, n_values) }
        }

        /// `fmi3SetFloat64`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetFloat64(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::fmi3::ffi::fmi3Float64,
            n_values: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi3::set_float64::<$model>(c, vr, nvr, values, n_values) }
        }

        /// `fmi3SetInt32`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetInt32(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::fmi3::ffi::fmi3Int32,
            n_values: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi3::set_int32::<$model>(c, vr, nvr, values, n_values) }
        }

        /// `fmi3SetBoolean`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetBoolean(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::fmi3::ffi::fmi3Boolean,
            n_values: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi3::set_boolean::<$model>(c, vr, nvr, values, n_values) }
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

        /// `fmi3GetNumberOfVariableDependencies`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
            c: $crate::fmi3::ffi::fmi3Instance,
            _value_reference: $crate::fmi3::ffi::fmi3ValueReference,
            _n_dependencies: *mut usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3GetNumberOfVariableDependencies",
                    "the dependencies are declared in the <ModelStructure> of modelDescription.xml",
                )
            }
        }

        /// `fmi3GetVariableDependencies`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetVariableDependencies(
            c: $crate::fmi3::ffi::fmi3Instance,
            _dependent: $crate::fmi3::ffi::fmi3ValueReference,
            _element_indices_of_dependent: *mut usize,
            _independents: *mut $crate::fmi3::ffi::fmi3ValueReference,
            _element_indices_of_independents: *mut usize,
            _dependency_kinds: *mut $crate::fmi3::ffi::fmi3DependencyKind,
            _n_dependencies: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3GetVariableDependencies",
                    "the dependencies are declared in the <ModelStructure> of modelDescription.xml",
                )
            }
        }

        /// `fmi3GetFMUState`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetFMUState(
            c: $crate::fmi3::ffi::fmi3Instance,
            state: *mut $crate::fmi3::ffi::fmi3FMUState,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::get_fmu_state::<$model>(c, state) }
        }

        /// `fmi3SetFMUState`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetFMUState(
            c: $crate::fmi3::ffi::fmi3Instance,
            state: $crate::fmi3::ffi::fmi3FMUState,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::set_fmu_state::<$model>(c, state) }
        }

        /// `fmi3FreeFMUState`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3FreeFMUState(
            c: $crate::fmi3::ffi::fmi3Instance,
            state: *mut $crate::fmi3::ffi::fmi3FMUState,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::free_fmu_state::<$model>(c, state) }
        }

        /// `fmi3SerializedFMUStateSize`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
            c: $crate::fmi3::ffi::fmi3Instance,
            state: $crate::fmi3::ffi::fmi3FMUState,
            size: *mut usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::serialized_fmu_state_size::<$model>(c, state, size) }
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
            unsafe { $crate::ffi::serialize_fmu_state::<$model>(c, state, bytes.cast(), size) }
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
            unsafe { $crate::ffi::deserialize_fmu_state::<$model>(c, bytes.cast(), size, state) }
        }

        /// `fmi3GetDirectionalDerivative`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
            c: $crate::fmi3::ffi::fmi3Instance,
            unknowns: *const $crate::fmi3::ffi::fmi3ValueReference,
            n_unknowns: usize,
            knowns: *const $crate::fmi3::ffi::fmi3ValueReference,
            n_knowns: usize,
            seed: *const $crate::fmi3::ffi::fmi3Float64,
            n_seed: usize,
            sensitivity: *mut $crate::fmi3::ffi::fmi3Float64,
            n_sensitivity: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::get_directional_derivative::<$model>(
                    c,
                    unknowns,
                    n_unknowns,
                    knowns,
                    n_knowns,
                    seed,
                    n_seed,
                    sensitivity,
                    n_sensitivity,
                )
            }
        }

        /// `fmi3GetAdjointDerivative`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetAdjointDerivative(
            c: $crate::fmi3::ffi::fmi3Instance,
            unknowns: *const $crate::fmi3::ffi::fmi3ValueReference,
            n_unknowns: usize,
            knowns: *const $crate::fmi3::ffi::fmi3ValueReference,
            n_knowns: usize,
            seed: *const $crate::fmi3::ffi::fmi3Float64,
            n_seed: usize,
            sensitivity: *mut $crate::fmi3::ffi::fmi3Float64,
            n_sensitivity: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::get_adjoint_derivative::<$model>(
                    c,
                    unknowns,
                    n_unknowns,
                    knowns,
                    n_knowns,
                    seed,
                    n_seed,
                    sensitivity,
                    n_sensitivity,
                )
            }
        }

        /// `fmi3GetIntervalDecimal`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetIntervalDecimal(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            _nvr: usize,
            _intervals: *mut $crate::fmi3::ffi::fmi3Float64,
            _qualifiers: *mut $crate::fmi3::ffi::fmi3IntervalQualifier,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3GetIntervalDecimal",
                    "the model has no clocks",
                )
            }
        }

        /// `fmi3GetIntervalFraction`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetIntervalFraction(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            _nvr: usize,
            _counters: *mut $crate::fmi3::ffi::fmi3UInt64,
            _resolutions: *mut $crate::fmi3::ffi::fmi3UInt64,
            _qualifiers: *mut $crate::fmi3::ffi::fmi3IntervalQualifier,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3GetIntervalFraction",
                    "the model has no clocks",
                )
            }
        }

        /// `fmi3GetShiftDecimal`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetShiftDecimal(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            _nvr: usize,
            _shifts: *mut $crate::fmi3::ffi::fmi3Float64,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3GetShiftDecimal",
                    "the model has no clocks",
                )
            }
        }

        /// `fmi3GetShiftFraction`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetShiftFraction(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            _nvr: usize,
            _counters: *mut $crate::fmi3::ffi::fmi3UInt64,
            _resolutions: *mut $crate::fmi3::ffi::fmi3UInt64,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3GetShiftFraction",
                    "the model has no clocks",
                )
            }
        }

        /// `fmi3SetIntervalDecimal`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetIntervalDecimal(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            _nvr: usize,
            _intervals: *const $crate::fmi3::ffi::fmi3Float64,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3SetIntervalDecimal",
                    "the model has no clocks",
                )
            }
        }

        /// `fmi3SetIntervalFraction`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetIntervalFraction(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            _nvr: usize,
            _counters: *const $crate::fmi3::ffi::fmi3UInt64,
            _resolutions: *const $crate::fmi3::ffi::fmi3UInt64,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3SetIntervalFraction",
                    "the model has no clocks",
                )
            }
        }

        /// `fmi3SetShiftDecimal`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetShiftDecimal(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            _nvr: usize,
            _shifts: *const $crate::fmi3::ffi::fmi3Float64,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3SetShiftDecimal",
                    "the model has no clocks",
                )
            }
        }

        /// `fmi3SetShiftFraction`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetShiftFraction(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            _nvr: usize,
            _counters: *const $crate::fmi3::ffi::fmi3UInt64,
            _resolutions: *const $crate::fmi3::ffi::fmi3UInt64,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3SetShiftFraction",
                    "the model has no clocks",
                )
            }
        }

        /// `fmi3UpdateDiscreteStates`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
            c: $crate::fmi3::ffi::fmi3Instance,
            discrete_states_need_update: *mut $crate::fmi3::ffi::fmi3Boolean,
            terminate_simulation: *mut $crate::fmi3::ffi::fmi3Boolean,
            nominals_changed: *mut $crate::fmi3::ffi::fmi3Boolean,
            values_changed: *mut $crate::fmi3::ffi::fmi3Boolean,
            next_event_time_defined: *mut $crate::fmi3::ffi::fmi3Boolean,
            next_event_time: *mut $crate::fmi3::ffi::fmi3Float64,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::update_discrete_states::<$model>(
                    c,
                    discrete_states_need_update,
                    terminate_simulation,
                    nominals_changed,
                    values_changed,
                    next_event_time_defined,
                    next_event_time,
                )
            }
        }

        /// `fmi3CompletedIntegratorStep`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
            c: $crate::fmi3::ffi::fmi3Instance,
            no_set_fmu_state_prior_to_current_point: $crate::fmi3::ffi::fmi3Boolean,
            enter_event_mode: *mut $crate::fmi3::ffi::fmi3Boolean,
            terminate_simulation: *mut $crate::fmi3::ffi::fmi3Boolean,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::completed_integrator_step::<$model>(
                    c,
                    no_set_fmu_state_prior_to_current_point,
                    enter_event_mode,
                    terminate_simulation,
                )
            }
        }

        /// `fmi3SetTime`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetTime(
            c: $crate::fmi3::ffi::fmi3Instance,
            time: $crate::fmi3::ffi::fmi3Float64,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::set_time::<$model>(c, time) }
        }

        /// `fmi3SetContinuousStates`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetContinuousStates(
            c: $crate::fmi3::ffi::fmi3Instance,
            x: *const $crate::fmi3::ffi::fmi3Float64,
            nx: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::set_continuous_states::<$model>(c, x, nx) }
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
                $crate::ffi::get_state_vector::<$model>(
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
                $crate::ffi::get_state_vector::<$model>(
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
                $crate::ffi::get_state_vector::<$model>(
                    c,
                    $crate::Function::GetNominalsOfContinuousStates,
                    values,
                    n,
                )
            }
        }

        /// `fmi3GetEventIndicators`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetEventIndicators(
            c: $crate::fmi3::ffi::fmi3Instance,
            values: *mut $crate::fmi3::ffi::fmi3Float64,
            n: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe { $crate::ffi::get_event_indicators::<$model>(c, values, n) }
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

        /// `fmi3GetOutputDerivatives`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetOutputDerivatives(
            c: $crate::fmi3::ffi::fmi3Instance,
            vr: *const $crate::fmi3::ffi::fmi3ValueReference,
            _nvr: usize,
            _orders: *const $crate::fmi3::ffi::fmi3Int32,
            _values: *mut $crate::fmi3::ffi::fmi3Float64,
            _n_values: usize,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3GetOutputDerivatives",
                    "maxOutputDerivativeOrder is 0",
                )
            }
        }

        /// `fmi3DoStep`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3DoStep(
            c: $crate::fmi3::ffi::fmi3Instance,
            current_communication_point: $crate::fmi3::ffi::fmi3Float64,
            communication_step_size: $crate::fmi3::ffi::fmi3Float64,
            no_set_fmu_state_prior_to_current_point: $crate::fmi3::ffi::fmi3Boolean,
            event_handling_needed: *mut $crate::fmi3::ffi::fmi3Boolean,
            terminate_simulation: *mut $crate::fmi3::ffi::fmi3Boolean,
            early_return: *mut $crate::fmi3::ffi::fmi3Boolean,
            last_successful_time: *mut $crate::fmi3::ffi::fmi3Float64,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::do_step::<$model>(
                    c,
                    current_communication_point,
                    communication_step_size,
                    no_set_fmu_state_prior_to_current_point,
                    event_handling_needed,
                    terminate_simulation,
                    early_return,
                    last_successful_time,
                )
            }
        }

        /// `fmi3ActivateModelPartition`.
        ///
        /// # Safety
        /// Arguments as the FMI 3.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3ActivateModelPartition(
            c: $crate::fmi3::ffi::fmi3Instance,
            _clock_reference: $crate::fmi3::ffi::fmi3ValueReference,
            _activation_time: $crate::fmi3::ffi::fmi3Float64,
        ) -> $crate::fmi3::ffi::fmi3Status {
            unsafe {
                $crate::ffi3::unsupported::<$model>(
                    c,
                    "fmi3ActivateModelPartition",
                    "the model has no Scheduled Execution interface",
                )
            }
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
