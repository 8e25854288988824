//! [`export_fmi2!`](crate::export_fmi2): the FMI 2.0 C API of a model, as exported
//! symbols forwarding to [`crate::ffi2`].

/// Defines every FMI 2.0 function as an exported `extern "C"` symbol for the model type.
///
/// Invoke it once, at the root of the model's `cdylib` crate. Two such crates cannot be
/// linked into one binary (their symbols clash), which is why the models' equations live
/// in libraries of their own.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        /// `fmi2GetTypesPlatform`.
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::ffi2::get_types_platform()
        }

        /// `fmi2GetVersion`.
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::ffi2::get_version()
        }

        /// `fmi2SetDebugLogging`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: $crate::ffi2::fmi2Component,
            logging_on: $crate::ffi2::fmi2Boolean,
            n_categories: usize,
            categories: *const $crate::ffi2::fmi2String,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::set_debug_logging::<$model>(c, logging_on, n_categories, categories) }
        }

        /// `fmi2Instantiate`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Instantiate(
            instance_name: $crate::ffi2::fmi2String,
            fmu_type: $crate::ffi2::fmi2Type,
            guid: $crate::ffi2::fmi2String,
            resource_location: $crate::ffi2::fmi2String,
            functions: *const $crate::ffi2::fmi2CallbackFunctions,
            visible: $crate::ffi2::fmi2Boolean,
            logging_on: $crate::ffi2::fmi2Boolean,
        ) -> $crate::ffi2::fmi2Component {
            unsafe {
                $crate::ffi2::instantiate::<$model>(
                    instance_name,
                    fmu_type,
                    guid,
                    resource_location,
                    functions,
                    visible,
                    logging_on,
                )
            }
        }

        /// `fmi2FreeInstance`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::ffi2::fmi2Component) {
            unsafe { $crate::ffi2::free_instance::<$model>(c) }
        }

        /// `fmi2SetupExperiment`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::ffi2::fmi2Component,
            tolerance_defined: $crate::ffi2::fmi2Boolean,
            tolerance: f64,
            start_time: f64,
            stop_time_defined: $crate::ffi2::fmi2Boolean,
            stop_time: f64,
        ) -> $crate::ffi2::fmi2Status {
            unsafe {
                $crate::ffi2::setup_experiment::<$model>(
                    c,
                    tolerance_defined,
                    tolerance,
                    start_time,
                    stop_time_defined,
                    stop_time,
                )
            }
        }

        $crate::export_fmi2!(@simple $model,
            fmi2EnterInitializationMode => enter_initialization_mode,
            fmi2ExitInitializationMode => exit_initialization_mode,
            fmi2Terminate => terminate,
            fmi2Reset => reset,
            fmi2CancelStep => cancel_step,
            fmi2EnterEventMode => enter_event_mode,
            fmi2EnterContinuousTimeMode => enter_continuous_time_mode
        );

        $crate::export_fmi2!(@get $model,
            fmi2GetReal => get_real: f64,
            fmi2GetInteger => get_integer: $crate::ffi2::fmi2Integer,
            fmi2GetBoolean => get_boolean: $crate::ffi2::fmi2Boolean,
            fmi2GetString => get_string: $crate::ffi2::fmi2String
        );

        $crate::export_fmi2!(@set $model,
            fmi2SetReal => set_real: f64,
            fmi2SetInteger => set_integer: $crate::ffi2::fmi2Integer,
            fmi2SetBoolean => set_boolean: $crate::ffi2::fmi2Boolean,
            fmi2SetString => set_string: $crate::ffi2::fmi2String
        );

        /// `fmi2GetFMUstate`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: $crate::ffi2::fmi2Component,
            state: *mut $crate::ffi2::fmi2FMUstate,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::get_fmu_state::<$model>(c, state) }
        }

        /// `fmi2SetFMUstate`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetFMUstate(
            c: $crate::ffi2::fmi2Component,
            state: $crate::ffi2::fmi2FMUstate,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::set_fmu_state::<$model>(c, state) }
        }

        /// `fmi2FreeFMUstate`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: $crate::ffi2::fmi2Component,
            state: *mut $crate::ffi2::fmi2FMUstate,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::free_fmu_state::<$model>(c, state) }
        }

        /// `fmi2SerializedFMUstateSize`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: $crate::ffi2::fmi2Component,
            state: $crate::ffi2::fmi2FMUstate,
            size: *mut usize,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::serialized_fmu_state_size::<$model>(c, state, size) }
        }

        /// `fmi2SerializeFMUstate`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: $crate::ffi2::fmi2Component,
            state: $crate::ffi2::fmi2FMUstate,
            bytes: *mut $crate::ffi2::fmi2Byte,
            size: usize,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::serialize_fmu_state::<$model>(c, state, bytes, size) }
        }

        /// `fmi2DeSerializeFMUstate`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: $crate::ffi2::fmi2Component,
            bytes: *const $crate::ffi2::fmi2Byte,
            size: usize,
            state: *mut $crate::ffi2::fmi2FMUstate,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::deserialize_fmu_state::<$model>(c, bytes, size, state) }
        }

        /// `fmi2GetDirectionalDerivative`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: $crate::ffi2::fmi2Component,
            unknowns: *const $crate::ffi2::fmi2ValueReference,
            n_unknowns: usize,
            knowns: *const $crate::ffi2::fmi2ValueReference,
            n_knowns: usize,
            dv_known: *const f64,
            dv_unknown: *mut f64,
        ) -> $crate::ffi2::fmi2Status {
            unsafe {
                $crate::ffi2::get_directional_derivative::<$model>(
                    c, unknowns, n_unknowns, knowns, n_knowns, dv_known, dv_unknown,
                )
            }
        }

        /// `fmi2SetRealInputDerivatives`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::ffi2::fmi2Component,
            vr: *const $crate::ffi2::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::ffi2::fmi2Integer,
            value: *const f64,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::unsupported::<$model>(c, $crate::Function::SetRealInputDerivatives) }
        }

        /// `fmi2GetRealOutputDerivatives`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::ffi2::fmi2Component,
            vr: *const $crate::ffi2::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::ffi2::fmi2Integer,
            value: *mut f64,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::unsupported::<$model>(c, $crate::Function::GetRealOutputDerivatives) }
        }

        /// `fmi2DoStep`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DoStep(
            c: $crate::ffi2::fmi2Component,
            current_communication_point: f64,
            communication_step_size: f64,
            no_set_fmu_state_prior_to_current_point: $crate::ffi2::fmi2Boolean,
        ) -> $crate::ffi2::fmi2Status {
            unsafe {
                $crate::ffi2::do_step::<$model>(
                    c,
                    current_communication_point,
                    communication_step_size,
                    no_set_fmu_state_prior_to_current_point,
                )
            }
        }

        $crate::export_fmi2!(@status $model,
            fmi2GetStatus => get_status: $crate::ffi2::fmi2Status,
            fmi2GetRealStatus => get_real_status: f64,
            fmi2GetIntegerStatus => get_integer_status: $crate::ffi2::fmi2Integer,
            fmi2GetBooleanStatus => get_boolean_status: $crate::ffi2::fmi2Boolean,
            fmi2GetStringStatus => get_string_status: $crate::ffi2::fmi2String
        );

        /// `fmi2NewDiscreteStates`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2NewDiscreteStates(
            c: $crate::ffi2::fmi2Component,
            event_info: *mut $crate::ffi2::fmi2EventInfo,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::new_discrete_states::<$model>(c, event_info) }
        }

        /// `fmi2CompletedIntegratorStep`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
            c: $crate::ffi2::fmi2Component,
            no_set_fmu_state_prior_to_current_point: $crate::ffi2::fmi2Boolean,
            enter_event_mode: *mut $crate::ffi2::fmi2Boolean,
            terminate_simulation: *mut $crate::ffi2::fmi2Boolean,
        ) -> $crate::ffi2::fmi2Status {
            unsafe {
                $crate::ffi2::completed_integrator_step::<$model>(
                    c,
                    no_set_fmu_state_prior_to_current_point,
                    enter_event_mode,
                    terminate_simulation,
                )
            }
        }

        /// `fmi2SetTime`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetTime(
            c: $crate::ffi2::fmi2Component,
            time: f64,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::set_time::<$model>(c, time) }
        }

        /// `fmi2SetContinuousStates`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetContinuousStates(
            c: $crate::ffi2::fmi2Component,
            x: *const f64,
            nx: usize,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::set_continuous_states::<$model>(c, x, nx) }
        }

        $crate::export_fmi2!(@vector $model,
            fmi2GetDerivatives => GetDerivatives,
            fmi2GetContinuousStates => GetContinuousStates,
            fmi2GetNominalsOfContinuousStates => GetNominalsOfContinuousStates
        );

        /// `fmi2GetEventIndicators`.
        ///
        /// # Safety
        /// Arguments as the FMI 2.0 standard defines them.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetEventIndicators(
            c: $crate::ffi2::fmi2Component,
            values: *mut f64,
            n: usize,
        ) -> $crate::ffi2::fmi2Status {
            unsafe { $crate::ffi2::get_event_indicators::<$model>(c, values, n) }
        }

        // Every function of the FMI 2.0 list is exported above, each with the
        // standard's signature: a compile error otherwise.
        $crate::fmi2::fmi2_functions!($crate::fmi2::assert_exports);
    };

    (@simple $model:ty, $($name:ident => $func:ident),* $(,)?) => {
        $(
            #[doc = concat!("`", stringify!($name), "`.")]
            ///
            /// # Safety
            /// Arguments as the FMI 2.0 standard defines them.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name(c: $crate::ffi2::fmi2Component) -> $crate::ffi2::fmi2Status {
                unsafe { $crate::ffi2::$func::<$model>(c) }
            }
        )*
    };

    (@get $model:ty, $($name:ident => $func:ident: $t:ty),* $(,)?) => {
        $(
            #[doc = concat!("`", stringify!($name), "`.")]
            ///
            /// # Safety
            /// Arguments as the FMI 2.0 standard defines them.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name(
                c: $crate::ffi2::fmi2Component,
                vr: *const $crate::ffi2::fmi2ValueReference,
                nvr: usize,
                value: *mut $t,
            ) -> $crate::ffi2::fmi2Status {
                unsafe { $crate::ffi2::$func::<$model>(c, vr, nvr, value) }
            }
        )*
    };

    (@set $model:ty, $($name:ident => $func:ident: $t:ty),* $(,)?) => {
        $(
            #[doc = concat!("`", stringify!($name), "`.")]
            ///
            /// # Safety
            /// Arguments as the FMI 2.0 standard defines them.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name(
                c: $crate::ffi2::fmi2Component,
                vr: *const $crate::ffi2::fmi2ValueReference,
                nvr: usize,
                value: *const $t,
            ) -> $crate::ffi2::fmi2Status {
                unsafe { $crate::ffi2::$func::<$model>(c, vr, nvr, value) }
            }
        )*
    };

    (@status $model:ty, $($name:ident => $func:ident: $t:ty),* $(,)?) => {
        $(
            #[doc = concat!("`", stringify!($name), "`.")]
            ///
            /// # Safety
            /// Arguments as the FMI 2.0 standard defines them.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name(
                c: $crate::ffi2::fmi2Component,
                kind: $crate::ffi2::fmi2StatusKind,
                value: *mut $t,
            ) -> $crate::ffi2::fmi2Status {
                unsafe { $crate::ffi2::$func::<$model>(c, kind, value) }
            }
        )*
    };

    (@vector $model:ty, $($name:ident => $function:ident),* $(,)?) => {
        $(
            #[doc = concat!("`", stringify!($name), "`.")]
            ///
            /// # Safety
            /// Arguments as the FMI 2.0 standard defines them.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name(
                c: $crate::ffi2::fmi2Component,
                values: *mut f64,
                n: usize,
            ) -> $crate::ffi2::fmi2Status {
                unsafe { $crate::ffi2::get_state_vector::<$model>(c, $crate::Function::$function, values, n) }
            }
        )*
    };
}
