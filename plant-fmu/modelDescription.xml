<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="InvertedPendulum" guid="{c4bece5f-4a8d-50c6-afba-b5a1bfe28639}" description="Nonlinear cart-pendulum of An and Choi (1995), eqs (5)-(7) with Table 1 parameters" author="an-choi-fmu contributors" version="0.1.0" generationTool="fmu-export 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="InvertedPendulum" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <CoSimulation modelIdentifier="InvertedPendulum" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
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
    <Category name="logStatusWarning" description="messages of calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="messages of calls that return fmi2Discard"/>
    <Category name="logStatusError" description="messages of calls that return fmi2Error"/>
    <Category name="logStatusFatal" description="messages of calls that return fmi2Fatal"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.02"/>
  <ModelVariables>
    <!-- Index for next variable = 1 -->
    <ScalarVariable name="u" valueReference="0" description="amplifier voltage, held constant over each communication step" causality="input" variability="continuous">
      <Real unit="V" start="0.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 2 -->
    <ScalarVariable name="theta" valueReference="1" description="pendulum angle from the upward vertical, positive in the direction the cart must move to bring it back" causality="output" variability="continuous">
      <Real unit="rad" nominal="1.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 3 -->
    <ScalarVariable name="theta_dot" valueReference="2" description="pendulum angular rate" causality="output" variability="continuous">
      <Real unit="rad/s" nominal="1.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 4 -->
    <ScalarVariable name="z" valueReference="3" description="cart position on the rail" causality="output" variability="continuous">
      <Real unit="m" nominal="1.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 5 -->
    <ScalarVariable name="z_dot" valueReference="4" description="cart velocity" causality="output" variability="continuous">
      <Real unit="m/s" nominal="1.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 6 -->
    <ScalarVariable name="theta_enc" valueReference="5" description="pendulum encoder reading: theta quantized to whole counts of theta_resolution, truncated toward zero" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- Index for next variable = 7 -->
    <ScalarVariable name="z_enc" valueReference="6" description="cart encoder reading: z quantized to whole counts of z_resolution, truncated toward zero" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- Index for next variable = 8 -->
    <ScalarVariable name="theta0" valueReference="7" description="initial pendulum angle" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 9 -->
    <ScalarVariable name="theta_dot0" valueReference="8" description="initial pendulum angular rate" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 10 -->
    <ScalarVariable name="z0" valueReference="9" description="initial cart position" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 11 -->
    <ScalarVariable name="z_dot0" valueReference="10" description="initial cart velocity" causality="parameter" variability="fixed">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 12 -->
    <ScalarVariable name="M" valueReference="11" description="cart mass, with its payload (Table 1)" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.96"/>
    </ScalarVariable>
    <!-- Index for next variable = 13 -->
    <ScalarVariable name="m" valueReference="12" description="pendulum mass (Table 1)" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.12"/>
    </ScalarVariable>
    <!-- Index for next variable = 14 -->
    <ScalarVariable name="l" valueReference="13" description="distance from the pivot to the pendulum&apos;s centre of mass (Table 1)" causality="parameter" variability="fixed">
      <Real unit="m" start="0.26"/>
    </ScalarVariable>
    <!-- Index for next variable = 15 -->
    <ScalarVariable name="J" valueReference="14" description="pendulum inertia about its centre of mass (Table 1)" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0016"/>
    </ScalarVariable>
    <!-- Index for next variable = 16 -->
    <ScalarVariable name="c" valueReference="15" description="viscous friction at the pivot (Table 1)" causality="parameter" variability="fixed">
      <Real unit="kg.m2/s" start="0.0017"/>
    </ScalarVariable>
    <!-- Index for next variable = 17 -->
    <ScalarVariable name="F" valueReference="16" description="viscous friction of the cart and motor (Table 1)" causality="parameter" variability="fixed">
      <Real unit="kg/s" start="23.5"/>
    </ScalarVariable>
    <!-- Index for next variable = 18 -->
    <ScalarVariable name="G" valueReference="17" description="motor force per volt of amplifier input (Table 1)" causality="parameter" variability="fixed">
      <Real unit="N/V" start="24.7"/>
    </ScalarVariable>
    <!-- Index for next variable = 19 -->
    <ScalarVariable name="g" valueReference="18" description="gravitational acceleration (Table 1)" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="9.8"/>
    </ScalarVariable>
    <!-- Index for next variable = 20 -->
    <ScalarVariable name="coupled" valueReference="19" description="true: the cart follows eq (5), with the pendulum&apos;s reaction force; false: the paper&apos;s decoupled eq (6)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- Index for next variable = 21 -->
    <ScalarVariable name="theta_resolution" valueReference="20" description="pendulum encoder resolution (2 pi / 2500 for the rig&apos;s 2500-pulse encoder); 0 turns quantization off" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0025132741228718345" min="0.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 22 -->
    <ScalarVariable name="z_resolution" valueReference="21" description="cart encoder resolution (2.11 mm per pulse on the rig); 0 turns quantization off" causality="parameter" variability="fixed">
      <Real unit="m" start="0.00211" min="0.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 23 -->
    <ScalarVariable name="integrator" valueReference="22" description="fixed-step integration scheme: 0 = Dormand-Prince 5 (fifth order, default), 1 = classical Runge-Kutta 4, 2 = explicit Euler, 3 = implicit Euler (Newton with the analytic Jacobian)" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="3"/>
    </ScalarVariable>
    <!-- Index for next variable = 24 -->
    <ScalarVariable name="integrator_step" valueReference="23" description="largest integrator sub-step; each communication step is split into equal sub-steps no longer than this" causality="parameter" variability="fixed">
      <Real unit="s" start="0.005" min="1e-9"/>
    </ScalarVariable>
    <!-- Index for next variable = 25 -->
    <ScalarVariable name="der(theta)" valueReference="24" description="time derivative of theta (Model Exchange)" causality="local" variability="continuous">
      <Real unit="rad/s" nominal="1.0" derivative="2"/>
    </ScalarVariable>
    <!-- Index for next variable = 26 -->
    <ScalarVariable name="der(theta_dot)" valueReference="25" description="angular acceleration of the pendulum, eqs (5)/(6) and (7) (Model Exchange)" causality="local" variability="continuous">
      <Real unit="rad/s2" nominal="1.0" derivative="3"/>
    </ScalarVariable>
    <!-- Index for next variable = 27 -->
    <ScalarVariable name="der(z)" valueReference="26" description="time derivative of z (Model Exchange)" causality="local" variability="continuous">
      <Real unit="m/s" nominal="1.0" derivative="4"/>
    </ScalarVariable>
    <!-- Index for next variable = 28 -->
    <ScalarVariable name="der(z_dot)" valueReference="27" description="cart acceleration, eq (5) or (6) (Model Exchange)" causality="local" variability="continuous">
      <Real unit="m/s2" nominal="1.0" derivative="5"/>
    </ScalarVariable>
    <!-- Index for next variable = 29 -->
    <ScalarVariable name="inertia_about_pivot" valueReference="28" description="false: J is the inertia about the centre of mass (Table 1), so the pivot inertia is J + m l^2; true: J is the inertia about the pivot" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- Index for next variable = 30 -->
    <ScalarVariable name="rail_limit" valueReference="29" description="half-length of the rail: the cart stops inelastically at |z| = rail_limit, and the impulse acts on the pendulum; 0 = an endless rail" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0" min="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="2"/>
      <Unknown index="3" dependencies="3"/>
      <Unknown index="4" dependencies="4"/>
      <Unknown index="5" dependencies="5"/>
      <Unknown index="6" dependencies="2"/>
      <Unknown index="7" dependencies="4"/>
    </Outputs>
    <Derivatives>
      <Unknown index="25" dependencies="3"/>
      <Unknown index="26" dependencies="1 2 3 5"/>
      <Unknown index="27" dependencies="5"/>
      <Unknown index="28" dependencies="1 2 3 5"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="8"/>
      <Unknown index="3" dependencies="9"/>
      <Unknown index="4" dependencies="10"/>
      <Unknown index="5" dependencies="11"/>
      <Unknown index="6" dependencies="8 21"/>
      <Unknown index="7" dependencies="10 22"/>
      <Unknown index="25" dependencies="9"/>
      <Unknown index="26" dependencies="1 8 9 11 12 13 14 15 16 17 18 19 20"/>
      <Unknown index="27" dependencies="11"/>
      <Unknown index="28" dependencies="1 8 9 11 12 13 14 15 16 17 18 19 20"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
