<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ModalOscillator2DOF" guid="{9a03526e-8cf5-5c42-92de-af2c997b86be}" description="Two-mode structure of Yang &amp; Menq (J. Sound Vib. 1998, Table 1) with harmonic modal excitation; exact discretization of the modal equations over each step (first-order-hold input), outputs the contact point motion" author="frictionfmu" version="0.1.0" license="MIT" generationTool="frictionfmu build_fmu.py (PythonFMU 0.7.0)" generationDateAndTime="2026-12-16T14:50:16Z" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="ModalOscillator2DOF" needsExecutionTool="true" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="deg">
      <BaseUnit rad="1" factor="0.017453292519943295"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Log messages with fmi2Warning status."/>
    <Category name="logStatusDiscard" description="Log messages with fmi2Discard status."/>
    <Category name="logStatusError" description="Log messages with fmi2Error status."/>
    <Category name="logStatusFatal" description="Log messages with fmi2Fatal status."/>
    <Category name="logAll" description="Log all messages."/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="60" stepSize="0.0019230769230769232"/>
  <ModelVariables>
    <ScalarVariable name="f_x" valueReference="0" description="Contact force on the structure at the contact point, x" causality="input" variability="continuous">
      <Real start="0" unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="f_y" valueReference="1" description="Contact force on the structure at the contact point, y" causality="input" variability="continuous">
      <Real start="0" unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="2" description="Displacement of the contact point, x = phi_1x q_1 + phi_2x q_2" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="3" description="Displacement of the contact point, y = phi_1y q_1 + phi_2y q_2" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="v_x" valueReference="4" description="Velocity of the contact point, x" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="v_y" valueReference="5" description="Velocity of the contact point, y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="m_1" valueReference="6" description="Modal mass of mode 1 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="kg" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="m_2" valueReference="7" description="Modal mass of mode 2 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="kg" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="f_1" valueReference="8" description="Natural frequency of mode 1 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.90000000000000002" unit="Hz" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="f_2" valueReference="9" description="Natural frequency of mode 2 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.1000000000000001" unit="Hz" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="zeta_1" valueReference="10" description="Modal damping ratio of mode 1 (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.02" unit="1" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="zeta_2" valueReference="11" description="Modal damping ratio of mode 2 (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.02" unit="1" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="phi_1x" valueReference="12" description="Mode shape of mode 1 at the contact, x" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="phi_1y" valueReference="13" description="Mode shape of mode 1 at the contact, y" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="phi_2x" valueReference="14" description="Mode shape of mode 2 at the contact, x" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="phi_2y" valueReference="15" description="Mode shape of mode 2 at the contact, y" causality="parameter" variability="fixed" initial="exact">
      <Real start="-1" unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="Q_1" valueReference="16" description="Modal excitation amplitude of mode 1 (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="N" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Q_2" valueReference="17" description="Modal excitation amplitude of mode 2 (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="N" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="alpha_1" valueReference="18" description="Modal excitation phase of mode 1: Q_1 cos(2 pi frequency t + alpha_1)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="alpha_2" valueReference="19" description="Modal excitation phase of mode 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="frequency" valueReference="20" description="Excitation frequency (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.3" unit="Hz" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="q0_1" valueReference="21" description="Initial modal displacement of mode 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="q0_2" valueReference="22" description="Initial modal displacement of mode 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="qd0_1" valueReference="23" description="Initial modal velocity of mode 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="qd0_2" valueReference="24" description="Initial modal velocity of mode 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="input_hold" valueReference="25" description="Input hold over a step: 1 first-order hold (ramp with the slope of the last two inputs), 0 zero-order hold" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1" min="0" max="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="" dependenciesKind=""/>
      <Unknown index="4" dependencies="" dependenciesKind=""/>
      <Unknown index="5" dependencies="" dependenciesKind=""/>
      <Unknown index="6" dependencies="" dependenciesKind=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="13 15 22 23" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="4" dependencies="14 16 22 23" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="5" dependencies="13 15 24 25" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="6" dependencies="14 16 24 25" dependenciesKind="dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
