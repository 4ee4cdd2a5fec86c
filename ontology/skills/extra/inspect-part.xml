<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's section 3.4: adding inspect-part without reprogramming the cell. -->
<SkillDocument xmlns="urn:kitfleet:skills" name="inspect-part">
  <!-- Section 3.4's example: a new action and predicate from existing primitives only. A
       cell that receives this document can inspect parts at once; place-part is replaced so
       that no part goes into a kit uninspected. -->
  <!-- The inspection's orientation result; PART_QUALITY_OK (constants.xml) holds its quality result. -->
  <SystemConstant name="PART_UPRIGHT" valueType="Boolean" description="the result of the last orientation check"/>
  <!-- Inspected means inspect-part ran for this part and both its checks passed (Bound: the
       results the vision action bound are of this part), and vision still sees it good and
       upright. The observables alone would hold of every good part before any inspection,
       and the planner would never need inspect-part. -->
  <Predicate name="part-is-inspected" description="?part has passed its quality inspection">
    <Parameter name="part" type="Part"/>
    <Definition>
      <And>
        <Bound constant="PART_QUALITY_OK" ref="part"/>
        <Bound constant="PART_UPRIGHT" ref="part"/>
        <Relation name="Quality-Ok"><Arg ref="part"/></Relation>
        <Not><Relation name="Is-Flipped"><Arg ref="part"/></Relation></Not>
      </And>
    </Definition>
  </Predicate>
  <VisionAction name="inspect-part" description="check the quality and the orientation of the held part">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="part" type="Part"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Precondition predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="endEffector-has-heldObject-part"><Arg ref="endeffector"/><Arg ref="part"/></Precondition>
    <Effect predicate="part-is-inspected"><Arg ref="part"/></Effect>
    <VisionCommand primitive="check-quality" bind="PART_QUALITY_OK"><Arg ref="part"/></VisionCommand>
    <VisionCommand primitive="check-orientation" bind="PART_UPRIGHT"><Arg ref="part"/></VisionCommand>
  </VisionAction>
  <!-- place-part as shipped, plus (part-is-inspected ?part). -->
  <RobotAction name="place-part" description="put the held part into the kit slot that look-for-slot found" override="true">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="part" type="Part"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Parameter name="kit" type="Kit"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Precondition functional="less-than"><Function name="quantity-of-parts-in-kit"><Arg ref="stockkeepingunit"/><Arg ref="kit"/></Function><Function name="capacity-of-parts-in-kit"><Arg ref="stockkeepingunit"/><Arg ref="kit"/></Function></Precondition>
    <Precondition predicate="robot-is-initialized"><Arg ref="robot"/></Precondition>
    <Precondition predicate="part-has-skuObject-sku"><Arg ref="part"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="part-is-inspected"><Arg ref="part"/></Precondition>
    <Precondition predicate="part-has-physicalLocation-refObject-endEffector"><Arg ref="part"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="endEffector-has-heldObject-part"><Arg ref="endeffector"/><Arg ref="part"/></Precondition>
    <Precondition predicate="endEffector-has-heldObject"><Arg ref="endeffector"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="endEffector-has-physicalLocation-refObject-robot"><Arg ref="endeffector"/><Arg ref="robot"/></Precondition>
    <Precondition predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="kit-exists"><Arg ref="kit"/></Precondition>
    <Precondition functional="equal-to"><Function name="slot-found-flag"/><Value>1</Value></Precondition>
    <Precondition predicate="slot-is-found"><Arg ref="kit"/><Arg ref="stockkeepingunit"/></Precondition>
    <Effect functional="increase"><Function name="current-quantity-of-parts-in-kit"><Arg ref="kit"/></Function><Value>1</Value></Effect>
    <Effect functional="increase"><Function name="quantity-of-parts-in-kit"><Arg ref="stockkeepingunit"/><Arg ref="kit"/></Function><Value>1</Value></Effect>
    <Effect functional="increase"><Function name="part-found-flag"/><Value>1</Value></Effect>
    <Effect functional="set-value"><Function name="slot-found-flag"/><Value>0</Value></Effect>
    <Effect predicate="slot-is-found" assert="false"><Arg ref="kit"/><Arg ref="stockkeepingunit"/></Effect>
    <Effect predicate="endEffector-has-heldObject-part" assert="false"><Arg ref="endeffector"/><Arg ref="part"/></Effect>
    <Effect predicate="endEffector-has-heldObject" assert="false"><Arg ref="endeffector"/><Arg ref="stockkeepingunit"/></Effect>
    <Effect predicate="part-has-physicalLocation-refObject-endEffector" assert="false"><Arg ref="part"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="part-has-physicalLocation-refObject-kit"><Arg ref="part"/><Arg ref="kit"/></Effect>
    <Effect predicate="endEffector-has-no-heldObject"><Arg ref="endeffector"/></Effect>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="FOUND_SLOT"/></CrclCommand>
    <CrclCommand command="SetEndEffector"><Arg value="1"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
</SkillDocument>
