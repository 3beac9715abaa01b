<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="lag" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f003}"
    description="First-order actuator lag tau y' = u - y, exact for u held over a step"
    generationTool="hand-written (rotorcosim tests)" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="lag" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUstate="true" canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous" description="commanded force">
      <Real start="0" unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="calculated" description="actuator force">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="tau" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="time constant">
      <Real start="0.1" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="y0" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="initial actuator force">
      <Real start="0" unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="fail_at" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="doStep fails for steps starting at or after this time">
      <Real start="1e300" unit="s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="4"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
