<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="InvertedPendulum" instantiationToken="{c4bece5f-4a8d-50c6-afba-b5a1bfe28639}" description="Nonlinear cart-pendulum of An and Choi (1995), eqs (5)-(7) with Table 1 parameters" author="an-choi-fmu contributors" version="0.1.0" generationTool="fmu-export 0.1.0" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="InvertedPendulum" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true"/>
  <CoSimulation modelIdentifier="InvertedPendulum" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="N/V">
      <BaseUnit m="-1" s="1" A="1"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="kg.m2/s">
      <BaseUnit kg="1" m="2" s="-1"/>
    </Unit>
    <Unit name="kg/s">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logCalls" description="every FMI function call with its arguments (debug logging)"/>
    <Category name="logStatusWarning" description="messages of calls that return fmi3Warning"/>
    <Category name="logStatusDiscard" description="messages of calls that return fmi3Discard"/>
    <Category name="logStatusError" description="messages of calls that return fmi3Error"/>
    <Category name="logStatusFatal" description="messages of calls that return fmi3Fatal"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.02"/>
  <ModelVariables>
    <Float64 name="time" valueReference="30" description="simulation time, the independent variable" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="0" description="amplifier voltage, held constant over each communication step" causality="input" variability="continuous" unit="V" start="0.0"/>
    <Float64 name="theta" valueReference="1" description="pendulum angle from the upward vertical, positive in the direction the cart must move to bring it back" causality="output" variability="continuous" unit="rad" nominal="1.0"/>
    <Float64 name="theta_dot" valueReference="2" description="pendulum angular rate" causality="output" variability="continuous" unit="rad/s" nominal="1.0"/>
    <Float64 name="z" valueReference="3" description="cart position on the rail" causality="output" variability="continuous" unit="m" nominal="1.0"/>
    <Float64 name="z_dot" valueReference="4" description="cart velocity" causality="output" variability="continuous" unit="m/s" nominal="1.0"/>
    <Float64 name="theta_enc" valueReference="5" description="pendulum encoder reading: theta quantized to whole counts of theta_resolution, truncated toward zero" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="z_enc" valueReference="6" description="cart encoder reading: z quantized to whole counts of z_resolution, truncated toward zero" causality="output" variability="continuous" unit="m"/>
    <Float64 name="theta0" valueReference="7" description="initial pendulum angle" causality="parameter" variability="fixed" unit="rad" start="0.0"/>
    <Float64 name="theta_dot0" valueReference="8" description="initial pendulum angular rate" causality="parameter" variability="fixed" unit="rad/s" start="0.0"/>
    <Float64 name="z0" valueReference="9" description="initial cart position" causality="parameter" variability="fixed" unit="m" start="0.0"/>
    <Float64 name="z_dot0" valueReference="10" description="initial cart velocity" causality="parameter" variability="fixed" unit="m/s" start="0.0"/>
    <Float64 name="M" valueReference="11" description="cart mass, with its payload (Table 1)" causality="parameter" variability="fixed" unit="kg" start="0.96"/>
    <Float64 name="m" valueReference="12" description="pendulum mass (Table 1)" causality="parameter" variability="fixed" unit="kg" start="0.12"/>
    <Float64 name="l" valueReference="13" description="distance from the pivot to the pendulum&apos;s centre of mass (Table 1)" causality="parameter" variability="fixed" unit="m" start="0.26"/>
    <Float64 name="J" valueReference="14" description="pendulum inertia about its centre of mass (Table 1)" causality="parameter" variability="fixed" unit="kg.m2" start="0.0016"/>
    <Float64 name="c" valueReference="15" description="viscous friction at the pivot (Table 1)" causality="parameter" variability="fixed" unit="kg.m2/s" start="0.0017"/>
    <Float64 name="F" valueReference="16" description="viscous friction of the cart and motor (Table 1)" causality="parameter" variability="fixed" unit="kg/s" start="23.5"/>
    <Float64 name="G" valueReference="17" description="motor force per volt of amplifier input (Table 1)" causality="parameter" variability="fixed" unit="N/V" start="24.7"/>
    <Float64 name="g" valueReference="18" description="gravitational acceleration (Table 1)" causality="parameter" variability="fixed" unit="m/s2" start="9.8"/>
    <Boolean name="coupled" valueReference="19" description="true: the cart follows eq (5), with the pendulum&apos;s reaction force; false: the paper&apos;s decoupled eq (6)" causality="parameter" variability="fixed" start="true"/>
    <Float64 name="theta_resolution" valueReference="20" description="pendulum encoder resolution (2 pi / 2500 for the rig&apos;s 2500-pulse encoder); 0 turns quantization off" causality="parameter" variability="fixed" unit="rad" min="0.0" start="0.0025132741228718345"/>
    <Float64 name="z_resolution" valueReference="21" description="cart encoder resolution (2.11 mm per pulse on the rig); 0 turns quantization off" causality="parameter" variability="fixed" unit="m" min="0.0" start="0.00211"/>
    <Int32 name="integrator" valueReference="22" description="fixed-step integration scheme: 0 = Dormand-Prince 5 (fifth order, default), 1 = classical Runge-Kutta 4, 2 = explicit Euler, 3 = implicit Euler (Newton with the analytic Jacobian)" causality="parameter" variability="fixed" min="0" max="3" start="0"/>
    <Float64 name="integrator_step" valueReference="23" description="largest integrator sub-step; each communication step is split into equal sub-steps no longer than this" causality="parameter" variability="fixed" unit="s" min="1e-9" start="0.005"/>
    <Float64 name="der(theta)" valueReference="24" description="time derivative of theta (Model Exchange)" causality="local" variability="continuous" unit="rad/s" nominal="1.0" derivative="1"/>
    <Float64 name="der(theta_dot)" valueReference="25" description="angular acceleration of the pendulum, eqs (5)/(6) and (7) (Model Exchange)" causality="local" variability="continuous" unit="rad/s2" nominal="1.0" derivative="2"/>
    <Float64 name="der(z)" valueReference="26" description="time derivative of z (Model Exchange)" causality="local" variability="continuous" unit="m/s" nominal="1.0" derivative="3"/>
    <Float64 name="der(z_dot)" valueReference="27" description="cart acceleration, eq (5) or (6) (Model Exchange)" causality="local" variability="continuous" unit="m/s2" nominal="1.0" derivative="4"/>
    <Boolean name="inertia_about_pivot" valueReference="28" description="false: J is the inertia about the centre of mass (Table 1), so the pivot inertia is J + m l^2; true: J is the inertia about the pivot" causality="parameter" variability="fixed" start="false"/>
    <Float64 name="rail_limit" valueReference="29" description="half-length of the rail: the cart stops inelastically at |z| = rail_limit, and the impulse acts on the pendulum; 0 = an endless rail" causality="parameter" variability="fixed" unit="m" min="0.0" start="0.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="1"/>
    <Output valueReference="2" dependencies="2"/>
    <Output valueReference="3" dependencies="3"/>
    <Output valueReference="4" dependencies="4"/>
    <Output valueReference="5" dependencies="1"/>
    <Output valueReference="6" dependencies="3"/>
    <ContinuousStateDerivative valueReference="24" dependencies="2"/>
    <ContinuousStateDerivative valueReference="25" dependencies="0 1 2 4"/>
    <ContinuousStateDerivative valueReference="26" dependencies="4"/>
    <ContinuousStateDerivative valueReference="27" dependencies="0 1 2 4"/>
    <InitialUnknown valueReference="1" dependencies="7"/>
    <InitialUnknown valueReference="2" dependencies="8"/>
    <InitialUnknown valueReference="3" dependencies="9"/>
    <InitialUnknown valueReference="4" dependencies="10"/>
    <InitialUnknown valueReference="5" dependencies="7 20"/>
    <InitialUnknown valueReference="6" dependencies="9 21"/>
    <InitialUnknown valueReference="24" dependencies="8"/>
    <InitialUnknown valueReference="25" dependencies="0 7 8 10 11 12 13 14 15 16 17 18 19"/>
    <InitialUnknown valueReference="26" dependencies="10"/>
    <InitialUnknown valueReference="27" dependencies="0 7 8 10 11 12 13 14 15 16 17 18 19"/>
  </ModelStructure>
</fmiModelDescription>
