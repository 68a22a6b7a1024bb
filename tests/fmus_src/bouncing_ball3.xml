<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="bouncing_ball3" instantiationToken="{8c4e810f-0012-4a5b-9d2e-bouncingbal3}"
  description="Bouncing ball with a state event (FMI 3.0)" generationTool="hpf-cosim tests">
  <ModelExchange modelIdentifier="bouncing_ball3" canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="m"/>
    <Unit name="m/s"/>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents"/>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="1000" causality="independent" variability="continuous"/>
    <Float64 name="h" valueReference="0" causality="output" variability="continuous" initial="exact" start="1" unit="m" description="height"/>
    <Float64 name="der(h)" valueReference="1" causality="local" variability="continuous" initial="calculated" derivative="0"/>
    <Float64 name="v" valueReference="2" causality="local" variability="continuous" initial="exact" start="0" unit="m/s"/>
    <Float64 name="der(v)" valueReference="3" causality="local" variability="continuous" initial="calculated" derivative="2"/>
    <Float64 name="g" valueReference="4" causality="parameter" variability="fixed" initial="exact" start="9.81"/>
    <Float64 name="e" valueReference="5" causality="parameter" variability="tunable" initial="exact" start="0.7"/>
    <Float64 name="v_min" valueReference="6" causality="parameter" variability="fixed" initial="exact" start="0.1"/>
    <Int32 name="bounces" valueReference="100" causality="output" variability="discrete" initial="calculated"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="0" dependencies="0"/>
    <Output valueReference="100" dependencies=""/>
    <ContinuousStateDerivative valueReference="1" dependencies="2"/>
    <ContinuousStateDerivative valueReference="3" dependencies=""/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="100"/>
    <EventIndicator valueReference="0" dependencies="0"/>
  </ModelStructure>
</fmiModelDescription>
