<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="dahlquist3" instantiationToken="{8c4e810f-0011-4a5b-9d2e-dahlquist0003}"
  description="Dahlquist test equation der(x) = k*x + u (FMI 3.0)" generationTool="hpf-cosim tests">
  <CoSimulation modelIdentifier="dahlquist3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false"/>
  <LogCategories>
    <Category name="logEvents"/>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="1000" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="0" causality="output" variability="continuous" initial="exact" start="1" description="state"/>
    <Float64 name="der(x)" valueReference="1" causality="local" variability="continuous" initial="calculated" derivative="0"/>
    <Float64 name="k" valueReference="2" causality="parameter" variability="tunable" initial="exact" start="-1"/>
    <Float64 name="u" valueReference="3" causality="input" variability="continuous" start="0"/>
    <Int32 name="nsub" valueReference="100" causality="parameter" variability="fixed" initial="exact" start="4" description="RK4 sub-steps per communication step"/>
    <Boolean name="positive" valueReference="200" causality="output" variability="discrete" initial="calculated"/>
    <String name="label" valueReference="300" causality="parameter" variability="fixed" initial="exact">
      <Start value="dahlquist"/>
    </String>
    <String name="sign" valueReference="301" causality="output" variability="discrete" initial="calculated"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="0" dependencies="0"/>
    <Output valueReference="200" dependencies="0"/>
    <Output valueReference="301" dependencies="0"/>
    <ContinuousStateDerivative valueReference="1" dependencies="0 3"/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="200"/>
    <InitialUnknown valueReference="301"/>
  </ModelStructure>
</fmiModelDescription>
