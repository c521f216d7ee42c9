<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FrictionContact2D" guid="{de3063ed-f666-5bc0-83cb-b8e6402dc7b0}" description="2D stick-slip friction contact (Yang &amp; Menq, J. Sound Vib. 1998): elastic element in series with a Coulomb point; exact response to straight-line input segments; outputs are the force on the moving body" author="frictionfmu" version="0.1.0" license="MIT" generationTool="frictionfmu build_fmu.py (PythonFMU 0.7.0)" generationDateAndTime="2026-12-16T14:50:15Z" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="FrictionContact2D" needsExecutionTool="true" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Log messages with fmi2Warning status."/>
    <Category name="logStatusDiscard" description="Log messages with fmi2Discard status."/>
    <Category name="logStatusError" description="Log messages with fmi2Error status."/>
    <Category name="logStatusFatal" description="Log messages with fmi2Fatal status."/>
    <Category name="logAll" description="Log all messages."/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="u_x" valueReference="0" description="Relative displacement of the moving body, x (straight line between communication points)" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="u_y" valueReference="1" description="Relative displacement of the moving body, y (straight line between communication points)" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="f_x" valueReference="2" description="Contact force on the moving body, x (minus the force on the ground k (u - w))" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="f_y" valueReference="3" description="Contact force on the moving body, y (minus the force on the ground k (u - w))" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="slipping" valueReference="4" description="True if the contact slipped on the segment ending at the current input" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="dissipated_energy" valueReference="5" description="Energy dissipated by friction since the start" causality="output" variability="continuous" initial="calculated">
      <Real unit="J" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="w_x" valueReference="6" description="Slip position of the contact point, x (w = u - k^-1 f)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="w_y" valueReference="7" description="Slip position of the contact point, y (w = u - k^-1 f)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="k_xx" valueReference="8" description="Contact stiffness k_xx (k symmetric positive definite: k_xx &gt; 0, k_xx k_yy &gt; k_xy^2)" causality="parameter" variability="fixed" initial="exact">
      <Real start="20" unit="N/m" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="k_xy" valueReference="9" description="Contact stiffness k_xy = k_yx" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="N/m"/>
    </ScalarVariable>
    <ScalarVariable name="k_yy" valueReference="10" description="Contact stiffness k_yy" causality="parameter" variability="fixed" initial="exact">
      <Real start="20" unit="N/m" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="mu" valueReference="11" description="Friction coefficient (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" unit="1" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="normal_load" valueReference="12" description="Normal load (&gt;= 0); slip limit mu * normal_load" causality="parameter" variability="fixed" initial="exact">
      <Real start="5" unit="N" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="f0_x" valueReference="13" description="Initial contact force on the moving body at the end of initialization, x (default 0: relaxed); a force beyond the slip limit mu*normal_load is returned onto it (radially for isotropic k)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="f0_y" valueReference="14" description="Initial contact force on the moving body at the end of initialization, y (default 0: relaxed); a force beyond the slip limit mu*normal_load is returned onto it (radially for isotropic k)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="N"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="1 2" dependenciesKind="dependent dependent"/>
      <Unknown index="4" dependencies="1 2" dependenciesKind="dependent dependent"/>
      <Unknown index="5" dependencies="1 2" dependenciesKind="dependent dependent"/>
      <Unknown index="6" dependencies="1 2" dependenciesKind="dependent dependent"/>
      <Unknown index="7" dependencies="1 2" dependenciesKind="dependent dependent"/>
      <Unknown index="8" dependencies="1 2" dependenciesKind="dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="9 10 11 12 13 14 15" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="4" dependencies="9 10 11 12 13 14 15" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="5" dependencies="9 10 11 12 13 14 15" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="6" dependencies="9 10 11 12 13 14 15" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="7" dependencies="1 9 10 11 12 13 14 15" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="8" dependencies="2 9 10 11 12 13 14 15" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
