<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="NonlinearController" guid="{d9bc9078-db98-5901-a796-351c4789c23f}" description="Sampled nonlinear (or linear) stabilizing controller of An and Choi (1995) with backward-difference rates" author="an-choi-fmu contributors" version="0.1.0" generationTool="fmu-export 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="NonlinearController" canHandleVariableCommunicationStepSize="false" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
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
    <Category name="logStatusWarning" description="messages of calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="messages of calls that return fmi2Discard"/>
    <Category name="logStatusError" description="messages of calls that return fmi2Error"/>
    <Category name="logStatusFatal" description="messages of calls that return fmi2Fatal"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.02"/>
  <ModelVariables>
    <!-- Index for next variable = 1 -->
    <ScalarVariable name="theta" valueReference="0" description="measured pendulum angle from the upward vertical" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 2 -->
    <ScalarVariable name="z" valueReference="1" description="measured cart position" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 3 -->
    <ScalarVariable name="u" valueReference="2" description="control voltage applied at this sample: computed from the inputs set now and the sample stored by the previous communication step (delayed by delay_samples, saturated at u_limit)" causality="output" variability="continuous">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- Index for next variable = 4 -->
    <ScalarVariable name="theta_dot_est" valueReference="3" description="backward-difference estimate of the pendulum rate at this sample, (theta_k - theta_(k-1)) / sample_period; 0 at the first sample" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- Index for next variable = 5 -->
    <ScalarVariable name="z_dot_est" valueReference="4" description="backward-difference estimate of the cart velocity at this sample, (z_k - z_(k-1)) / sample_period; 0 at the first sample" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- Index for next variable = 6 -->
    <ScalarVariable name="nonlinear" valueReference="5" description="true: the paper&apos;s nonlinear law (eqs 16-25); false: the linear law u = kp . x (eq 32)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- Index for next variable = 7 -->
    <ScalarVariable name="kp1" valueReference="6" description="gain on theta, eq (29)" causality="parameter" variability="fixed">
      <Real unit="V/rad" start="3.6542"/>
    </ScalarVariable>
    <!-- Index for next variable = 8 -->
    <ScalarVariable name="kp2" valueReference="7" description="gain on theta_dot, eq (29)" causality="parameter" variability="fixed">
      <Real unit="V.s/rad" start="0.6098"/>
    </ScalarVariable>
    <!-- Index for next variable = 9 -->
    <ScalarVariable name="kp3" valueReference="8" description="gain on z, eq (29)" causality="parameter" variability="fixed">
      <Real unit="V/m" start="1.8022"/>
    </ScalarVariable>
    <!-- Index for next variable = 10 -->
    <ScalarVariable name="kp4" valueReference="9" description="gain on z_dot, eq (29)" causality="parameter" variability="fixed">
      <Real unit="V.s/m" start="1.8692"/>
    </ScalarVariable>
    <!-- Index for next variable = 11 -->
    <ScalarVariable name="gain_scale" valueReference="10" description="multiplies all four gains (the experiment used about 1.2)" causality="parameter" variability="fixed">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 12 -->
    <ScalarVariable name="beta" valueReference="11" description="beta = G/(M+m) of the model the nonlinear law was designed for (Table 1)" causality="parameter" variability="fixed">
      <Real unit="m/s2/V" start="22.870370370370367"/>
    </ScalarVariable>
    <!-- Index for next variable = 13 -->
    <ScalarVariable name="g" valueReference="12" description="gravitational acceleration used by the nonlinear law" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="9.8"/>
    </ScalarVariable>
    <!-- Index for next variable = 14 -->
    <ScalarVariable name="sample_period" valueReference="13" description="sampling period; every communication step must be exactly this long" causality="parameter" variability="fixed">
      <Real unit="s" start="0.02" min="1e-9"/>
    </ScalarVariable>
    <!-- Index for next variable = 15 -->
    <ScalarVariable name="delay_samples" valueReference="14" description="samples between computing u and applying it: 0 applies it at once, 1 is the one-sample delay of eq (30); u is 0 until the first delayed value arrives" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="1000"/>
    </ScalarVariable>
    <!-- Index for next variable = 16 -->
    <ScalarVariable name="u_limit" valueReference="15" description="symmetric saturation of u; 0 turns it off" causality="parameter" variability="fixed">
      <Real unit="V" start="0.0" min="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="1 2"/>
      <Unknown index="4" dependencies="1 2"/>
      <Unknown index="5" dependencies="1 2"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="1 2 6 7 8 9 10 11 12 13 15 16"/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
