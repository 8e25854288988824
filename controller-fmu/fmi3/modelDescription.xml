<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="NonlinearController" instantiationToken="{d9bc9078-db98-5901-a796-351c4789c23f}" description="Sampled nonlinear (or linear) stabilizing controller of An and Choi (1995) with backward-difference rates" author="an-choi-fmu contributors" version="0.1.0" generationTool="fmu-export 0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="NonlinearController" canHandleVariableCommunicationStepSize="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="V.s/m">
      <BaseUnit kg="1" m="1" s="-2" A="-1"/>
    </Unit>
    <Unit name="V.s/rad">
      <BaseUnit kg="1" m="2" s="-2" A="-1" rad="-1"/>
    </Unit>
    <Unit name="V/m">
      <BaseUnit kg="1" m="1" s="-3" A="-1"/>
    </Unit>
    <Unit name="V/rad">
      <BaseUnit kg="1" m="2" s="-3" A="-1" rad="-1"/>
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
    <Unit name="m/s2/V">
      <BaseUnit kg="-1" m="-1" s="1" A="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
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
    <Float64 name="time" valueReference="16" description="simulation time, the independent variable" causality="independent" variability="continuous"/>
    <Float64 name="theta" valueReference="0" description="measured pendulum angle from the upward vertical" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="z" valueReference="1" description="measured cart position" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="u" valueReference="2" description="control voltage applied at this sample: computed from the inputs set now and the sample stored by the previous communication step (delayed by delay_samples, saturated at u_limit)" causality="output" variability="continuous" unit="V"/>
    <Float64 name="theta_dot_est" valueReference="3" description="backward-difference estimate of the pendulum rate at this sample, (theta_k - theta_(k-1)) / sample_period; 0 at the first sample" causality="output" variability="continuous" unit="rad/s"/>
    <Float64 name="z_dot_est" valueReference="4" description="backward-difference estimate of the cart velocity at this sample, (z_k - z_(k-1)) / sample_period; 0 at the first sample" causality="output" variability="continuous" unit="m/s"/>
    <Boolean name="nonlinear" valueReference="5" description="true: the paper&apos;s nonlinear law (eqs 16-25); false: the linear law u = kp . x (eq 32)" causality="parameter" variability="fixed" start="true"/>
    <Float64 name="kp1" valueReference="6" description="gain on theta, eq (29)" causality="parameter" variability="fixed" unit="V/rad" start="3.6542"/>
    <Float64 name="kp2" valueReference="7" description="gain on theta_dot, eq (29)" causality="parameter" variability="fixed" unit="V.s/rad" start="0.6098"/>
    <Float64 name="kp3" valueReference="8" description="gain on z, eq (29)" causality="parameter" variability="fixed" unit="V/m" start="1.8022"/>
    <Float64 name="kp4" valueReference="9" description="gain on z_dot, eq (29)" causality="parameter" variability="fixed" unit="V.s/m" start="1.8692"/>
    <Float64 name="gain_scale" valueReference="10" description="multiplies all four gains (the experiment used about 1.2)" causality="parameter" variability="fixed" start="1.0"/>
    <Float64 name="beta" valueReference="11" description="beta = G/(M+m) of the model the nonlinear law was designed for (Table 1)" causality="parameter" variability="fixed" unit="m/s2/V" start="22.870370370370367"/>
    <Float64 name="g" valueReference="12" description="gravitational acceleration used by the nonlinear law" causality="parameter" variability="fixed" unit="m/s2" start="9.8"/>
    <Float64 name="sample_period" valueReference="13" description="sampling period; every communication step must be exactly this long" causality="parameter" variability="fixed" unit="s" min="1e-9" start="0.02"/>
    <Int32 name="delay_samples" valueReference="14" description="samples between computing u and applying it: 0 applies it at once, 1 is the one-sample delay of eq (30); u is 0 until the first delayed value arrives" causality="parameter" variability="fixed" min="0" max="1000" start="0"/>
    <Float64 name="u_limit" valueReference="15" description="symmetric saturation of u; 0 turns it off" causality="parameter" variability="fixed" unit="V" min="0.0" start="0.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="0 1"/>
    <Output valueReference="3" dependencies="0 1"/>
    <Output valueReference="4" dependencies="0 1"/>
    <InitialUnknown valueReference="2" dependencies="0 1 5 6 7 8 9 10 11 12 14 15"/>
    <InitialUnknown valueReference="3" dependencies=""/>
    <InitialUnknown valueReference="4" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
