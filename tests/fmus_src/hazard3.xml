<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="hazard3" instantiationToken="{8c4e810f-0031-4a5b-9d2e-hazard000001}"
  description="der(x) = k*x + u that crashes, hangs or fails on request (mode, at; FMI 3.0)" generationTool="hpf-cosim tests">
  <CoSimulation modelIdentifier="hazard3" canHandleVariableCommunicationStepSize="true"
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
    <Float64 name="at" valueReference="4" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Int32 name="mode" valueReference="100" causality="parameter" variability="fixed" initial="exact" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="0" dependencies=""/>
    <ContinuousStateDerivative valueReference="1" dependencies="0 3"/>
    <InitialUnknown valueReference="1"/>
  </ModelStructure>
</fmiModelDescription>
