<?xml version="1.0" encoding="UTF-8"?>
<!-- Robot actions of the kitting cell (Figure 7), each a CRCL command sequence (section 4.3.1). Preconditions and effects are NIST's (PDDLplans/domain-kitting.pddl) plus the vision results each motion needs: the robot moves to the pose its vision action stored. -->
<SkillDocument xmlns="urn:kitfleet:skills" name="robot-actions">
  <!-- Not in NIST's domain; every other robot action requires it. -->
  <RobotAction name="init-robot" description="bring the robot to a known state at the safe pose">
    <Parameter name="robot" type="Robot"/>
    <Effect predicate="robot-is-initialized"><Arg ref="robot"/></Effect>
    <CrclCommand command="InitCanon"/>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
  <RobotAction name="attach-endEffector" description="pick up an end effector from its holder in the changing station">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="endeffectorholder" type="EndEffectorHolder"/>
    <Parameter name="endeffectorchangingstation" type="EndEffectorChangingStation"/>
    <Precondition predicate="robot-is-initialized"><Arg ref="robot"/></Precondition>
    <Precondition predicate="endEffector-is-found"><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="endEffectorHolder-has-endEffector"><Arg ref="endeffectorholder"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="endEffectorChangingStation-has-endEffectorHolder"><Arg ref="endeffectorchangingstation"/><Arg ref="endeffectorholder"/></Precondition>
    <Precondition predicate="endEffectorHolder-has-physicalLocation-refObject-changingStation"><Arg ref="endeffectorholder"/><Arg ref="endeffectorchangingstation"/></Precondition>
    <Precondition predicate="endEffector-has-physicalLocation-refObject-endEffectorHolder"><Arg ref="endeffector"/><Arg ref="endeffectorholder"/></Precondition>
    <Precondition predicate="robot-has-no-endEffector"><Arg ref="robot"/></Precondition>
    <Effect predicate="endEffector-has-physicalLocation-refObject-endEffectorHolder" assert="false"><Arg ref="endeffector"/><Arg ref="endeffectorholder"/></Effect>
    <Effect predicate="endEffectorHolder-has-endEffector" assert="false"><Arg ref="endeffectorholder"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="robot-has-no-endEffector" assert="false"><Arg ref="robot"/></Effect>
    <Effect predicate="endEffector-is-found" assert="false"><Arg ref="endeffector"/></Effect>
    <Effect predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="endEffector-has-physicalLocation-refObject-robot"><Arg ref="endeffector"/><Arg ref="robot"/></Effect>
    <Effect predicate="endEffector-has-no-heldObject"><Arg ref="endeffector"/></Effect>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="FOUND_END_EFFECTOR"/></CrclCommand>
    <CrclCommand command="CloseToolChanger"/>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
  <RobotAction name="detach-endEffector" description="leave the end effector in a holder of the changing station">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="endeffectorholder" type="EndEffectorHolder"/>
    <Parameter name="endeffectorchangingstation" type="EndEffectorChangingStation"/>
    <Precondition predicate="robot-is-initialized"><Arg ref="robot"/></Precondition>
    <Precondition predicate="endEffectorHolder-is-found"><Arg ref="endeffectorholder"/></Precondition>
    <Precondition predicate="endEffector-has-no-heldObject"><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="endEffectorChangingStation-has-endEffectorHolder"><Arg ref="endeffectorchangingstation"/><Arg ref="endeffectorholder"/></Precondition>
    <Precondition predicate="endEffectorHolder-has-physicalLocation-refObject-changingStation"><Arg ref="endeffectorholder"/><Arg ref="endeffectorchangingstation"/></Precondition>
    <Precondition predicate="endEffector-has-physicalLocation-refObject-robot"><Arg ref="endeffector"/><Arg ref="robot"/></Precondition>
    <Precondition predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Precondition>
    <Effect predicate="endEffectorHolder-has-endEffector"><Arg ref="endeffectorholder"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="robot-has-endEffector" assert="false"><Arg ref="robot"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="endEffector-has-physicalLocation-refObject-endEffectorHolder"><Arg ref="endeffector"/><Arg ref="endeffectorholder"/></Effect>
    <Effect predicate="robot-has-no-endEffector"><Arg ref="robot"/></Effect>
    <Effect predicate="endEffector-has-physicalLocation-refObject-robot" assert="false"><Arg ref="endeffector"/><Arg ref="robot"/></Effect>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="FOUND_END_EFFECTOR_HOLDER"/></CrclCommand>
    <CrclCommand command="OpenToolChanger"/>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
  <RobotAction name="take-kitTray" description="take an empty kit tray out of its box">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="kittray" type="KitTray"/>
    <Parameter name="largeboxwithemptykittrays" type="LargeBoxWithEmptyKitTrays"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Precondition functional="greater-than"><Function name="quantity-of-kittrays-in-lbwekt"><Arg ref="largeboxwithemptykittrays"/></Function><Value>0</Value></Precondition>
    <Precondition predicate="robot-is-initialized"><Arg ref="robot"/></Precondition>
    <Precondition predicate="kitTray-is-found"><Arg ref="kittray"/></Precondition>
    <Precondition predicate="endEffector-is-for-kitTraySKU"><Arg ref="endeffector"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="endEffector-has-no-heldObject"><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="kitTray-has-physicalLocation-refObject-lbwekt"><Arg ref="kittray"/><Arg ref="largeboxwithemptykittrays"/></Precondition>
    <Precondition predicate="kitTray-has-skuObject-sku"><Arg ref="kittray"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="endEffector-has-physicalLocation-refObject-robot"><Arg ref="endeffector"/><Arg ref="robot"/></Precondition>
    <Effect functional="decrease"><Function name="quantity-of-kittrays-in-lbwekt"><Arg ref="largeboxwithemptykittrays"/></Function><Value>1</Value></Effect>
    <Effect predicate="kitTray-has-physicalLocation-refObject-lbwekt" assert="false"><Arg ref="kittray"/><Arg ref="largeboxwithemptykittrays"/></Effect>
    <Effect predicate="kitTray-is-found" assert="false"><Arg ref="kittray"/></Effect>
    <Effect predicate="kitTray-has-physicalLocation-refObject-endEffector"><Arg ref="kittray"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="endEffector-has-heldObject-kitTray"><Arg ref="endeffector"/><Arg ref="kittray"/></Effect>
    <Effect predicate="endEffector-has-no-heldObject" assert="false"><Arg ref="endeffector"/></Effect>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="FOUND_KIT_TRAY"/></CrclCommand>
    <CrclCommand command="SetEndEffector"><Arg value="0"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
  <RobotAction name="place-kitTray" description="put the held kit tray on the free place of the work table that look-for-workTable found">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="kittray" type="KitTray"/>
    <Parameter name="worktable" type="WorkTable"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Precondition predicate="robot-is-initialized"><Arg ref="robot"/></Precondition>
    <Precondition predicate="workTable-is-found"><Arg ref="worktable"/></Precondition>
    <Precondition predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="endEffector-has-heldObject-kitTray"><Arg ref="endeffector"/><Arg ref="kittray"/></Precondition>
    <Precondition predicate="endEffector-has-physicalLocation-refObject-robot"><Arg ref="endeffector"/><Arg ref="robot"/></Precondition>
    <Precondition predicate="kitTray-has-physicalLocation-refObject-endEffector"><Arg ref="kittray"/><Arg ref="endeffector"/></Precondition>
    <Effect predicate="kitTray-has-physicalLocation-refObject-workTable"><Arg ref="kittray"/><Arg ref="worktable"/></Effect>
    <Effect predicate="kitTray-has-physicalLocation-refObject-endEffector" assert="false"><Arg ref="kittray"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="endEffector-has-heldObject-kitTray" assert="false"><Arg ref="endeffector"/><Arg ref="kittray"/></Effect>
    <Effect predicate="endEffector-has-no-heldObject"><Arg ref="endeffector"/></Effect>
    <Effect predicate="workTable-has-objectOnTable-kitTray"><Arg ref="worktable"/><Arg ref="kittray"/></Effect>
    <Effect predicate="workTable-has-no-objectOnTable" assert="false"><Arg ref="worktable"/></Effect>
    <Effect predicate="workTable-is-found" assert="false"><Arg ref="worktable"/></Effect>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="FOUND_WORK_TABLE"/></CrclCommand>
    <CrclCommand command="SetEndEffector"><Arg value="1"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
  <!-- NIST's bookkeeping action: nothing moves, so the only CRCL command is a Message. -->
  <RobotAction name="create-kit" description="record that the kit tray on the table now carries a kit under construction">
    <Parameter name="kit" type="Kit"/>
    <Parameter name="kittray" type="KitTray"/>
    <Parameter name="worktable" type="WorkTable"/>
    <Precondition predicate="kit-has-kitTray"><Arg ref="kit"/><Arg ref="kittray"/></Precondition>
    <Precondition predicate="workTable-has-objectOnTable-kitTray"><Arg ref="worktable"/><Arg ref="kittray"/></Precondition>
    <Precondition predicate="kitTray-has-physicalLocation-refObject-kit"><Arg ref="kittray"/><Arg ref="kit"/></Precondition>
    <Precondition predicate="kitTray-has-physicalLocation-refObject-workTable"><Arg ref="kittray"/><Arg ref="worktable"/></Precondition>
    <Effect predicate="workTable-has-objectOnTable-kitTray" assert="false"><Arg ref="worktable"/><Arg ref="kittray"/></Effect>
    <Effect predicate="workTable-has-objectOnTable-kit"><Arg ref="worktable"/><Arg ref="kit"/></Effect>
    <Effect predicate="kit-has-physicalLocation-refObject-workTable"><Arg ref="kit"/><Arg ref="worktable"/></Effect>
    <Effect predicate="kitTray-has-physicalLocation-refObject-workTable" assert="false"><Arg ref="kittray"/><Arg ref="worktable"/></Effect>
    <Effect predicate="kit-exists"><Arg ref="kit"/></Effect>
    <CrclCommand command="Message"><Arg value="kit created"/></CrclCommand>
  </RobotAction>
  <RobotAction name="take-part" description="pick the part that look-for-part found">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="part" type="Part"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Parameter name="partstray" type="PartsTray"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="kit" type="Kit"/>
    <Precondition functional="greater-than"><Function name="quantity-of-parts-in-partstray"><Arg ref="partstray"/></Function><Value>0</Value></Precondition>
    <Precondition predicate="robot-is-initialized"><Arg ref="robot"/></Precondition>
    <Precondition predicate="endEffector-is-for-partSKU"><Arg ref="endeffector"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="endEffector-has-no-heldObject"><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="part-is-found"><Arg ref="part"/></Precondition>
    <Precondition predicate="kit-exists"><Arg ref="kit"/></Precondition>
    <Precondition predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="part-has-physicalLocation-refObject-partsTray"><Arg ref="part"/><Arg ref="partstray"/></Precondition>
    <Precondition predicate="part-is-upright"><Arg ref="part"/></Precondition>
    <Precondition predicate="partsVessel-has-part"><Arg ref="partstray"/><Arg ref="part"/></Precondition>
    <Precondition predicate="part-has-skuObject-sku"><Arg ref="part"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="endEffector-has-physicalLocation-refObject-robot"><Arg ref="endeffector"/><Arg ref="robot"/></Precondition>
    <Effect functional="decrease"><Function name="quantity-of-parts-in-partstray"><Arg ref="partstray"/></Function><Value>1</Value></Effect>
    <Effect predicate="endEffector-has-no-heldObject" assert="false"><Arg ref="endeffector"/></Effect>
    <Effect predicate="part-has-physicalLocation-refObject-endEffector"><Arg ref="part"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="part-has-physicalLocation-refObject-partsTray" assert="false"><Arg ref="part"/><Arg ref="partstray"/></Effect>
    <Effect predicate="partsVessel-has-part" assert="false"><Arg ref="partstray"/><Arg ref="part"/></Effect>
    <Effect predicate="endEffector-has-heldObject-part"><Arg ref="endeffector"/><Arg ref="part"/></Effect>
    <Effect predicate="endEffector-has-heldObject"><Arg ref="endeffector"/><Arg ref="stockkeepingunit"/></Effect>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="FOUND_PART"/></CrclCommand>
    <CrclCommand command="SetEndEffector"><Arg value="0"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
  <!-- Recovery as a skill: a part the gripper dropped is picked where it fell, and the plan
       goes on from there (look-for-part binds it, look-for-slot and place-part put it in). -->
  <RobotAction name="retrieve-part" description="pick up a part that fell outside every tray">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="part" type="Part"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="kit" type="Kit"/>
    <Precondition predicate="robot-is-initialized"><Arg ref="robot"/></Precondition>
    <Precondition predicate="endEffector-is-for-partSKU"><Arg ref="endeffector"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="endEffector-has-no-heldObject"><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="part-is-found"><Arg ref="part"/></Precondition>
    <Precondition predicate="kit-exists"><Arg ref="kit"/></Precondition>
    <Precondition predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="part-is-loose"><Arg ref="part"/></Precondition>
    <Precondition predicate="part-is-upright"><Arg ref="part"/></Precondition>
    <Precondition predicate="part-has-skuObject-sku"><Arg ref="part"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="endEffector-has-physicalLocation-refObject-robot"><Arg ref="endeffector"/><Arg ref="robot"/></Precondition>
    <Effect predicate="endEffector-has-no-heldObject" assert="false"><Arg ref="endeffector"/></Effect>
    <Effect predicate="part-is-loose" assert="false"><Arg ref="part"/></Effect>
    <Effect predicate="part-has-physicalLocation-refObject-endEffector"><Arg ref="part"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="endEffector-has-heldObject-part"><Arg ref="endeffector"/><Arg ref="part"/></Effect>
    <Effect predicate="endEffector-has-heldObject"><Arg ref="endeffector"/><Arg ref="stockkeepingunit"/></Effect>
    <!-- A gripper that lost its part is still closed: open it before the approach. -->
    <CrclCommand command="SetEndEffector"><Arg value="1"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="FOUND_PART"/></CrclCommand>
    <CrclCommand command="SetEndEffector"><Arg value="0"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
  <!-- Recovery as a skill: the part BuildKit found flipped or faulty (held, or still in its
       tray or kit slot) goes to REJECT_LOCATION, and no plan uses it again. -->
  <RobotAction name="set-aside-part" description="put a part that must not go into a kit at the reject location">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="part" type="Part"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Precondition predicate="robot-is-initialized"><Arg ref="robot"/></Precondition>
    <Precondition predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="endEffector-is-for-partSKU"><Arg ref="endeffector"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="part-has-skuObject-sku"><Arg ref="part"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="part-is-unfit"><Arg ref="part"/></Precondition>
    <Effect predicate="part-is-loose"><Arg ref="part"/></Effect>
    <Effect predicate="endEffector-has-heldObject-part" assert="false"><Arg ref="endeffector"/><Arg ref="part"/></Effect>
    <Effect predicate="endEffector-has-no-heldObject"><Arg ref="endeffector"/></Effect>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg ref="part"/></CrclCommand>
    <CrclCommand command="SetEndEffector"><Arg value="0"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="REJECT_LOCATION"/></CrclCommand>
    <CrclCommand command="SetEndEffector"><Arg value="1"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
  <!-- Figures 8 and 9: NIST's place-part with the paper's slot-found-flag test and reset, decomposed into MoveTo SAFE, MoveTo FOUND_SLOT, open the gripper (CRCL SetEndEffector 1), MoveTo SAFE. -->
  <RobotAction name="place-part" description="put the held part into the kit slot that look-for-slot found">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="part" type="Part"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Parameter name="kit" type="Kit"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Precondition functional="less-than"><Function name="quantity-of-parts-in-kit"><Arg ref="stockkeepingunit"/><Arg ref="kit"/></Function><Function name="capacity-of-parts-in-kit"><Arg ref="stockkeepingunit"/><Arg ref="kit"/></Function></Precondition>
    <Precondition predicate="robot-is-initialized"><Arg ref="robot"/></Precondition>
    <Precondition predicate="part-has-skuObject-sku"><Arg ref="part"/><Arg ref="stockkeepingunit"/></Precondition>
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
  <RobotAction name="take-kit" description="lift the finished kit off the work table">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="kit" type="Kit"/>
    <Parameter name="kittray" type="KitTray"/>
    <Parameter name="worktable" type="WorkTable"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Precondition functional="equal-to"><Function name="current-quantity-of-parts-in-kit"><Arg ref="kit"/></Function><Function name="final-quantity-of-parts-in-kit"><Arg ref="kit"/></Function></Precondition>
    <Precondition predicate="robot-is-initialized"><Arg ref="robot"/></Precondition>
    <Precondition predicate="endEffector-has-physicalLocation-refObject-robot"><Arg ref="endeffector"/><Arg ref="robot"/></Precondition>
    <Precondition predicate="kit-has-kitTray"><Arg ref="kit"/><Arg ref="kittray"/></Precondition>
    <Precondition predicate="endEffector-is-for-kitTraySKU"><Arg ref="endeffector"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="kitTray-has-skuObject-sku"><Arg ref="kittray"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="endEffector-has-no-heldObject"><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="kit-exists"><Arg ref="kit"/></Precondition>
    <Precondition predicate="kit-has-physicalLocation-refObject-workTable"><Arg ref="kit"/><Arg ref="worktable"/></Precondition>
    <Effect predicate="workTable-has-objectOnTable-kit" assert="false"><Arg ref="worktable"/><Arg ref="kit"/></Effect>
    <Effect predicate="kit-has-physicalLocation-refObject-workTable" assert="false"><Arg ref="kit"/><Arg ref="worktable"/></Effect>
    <Effect predicate="workTable-has-no-objectOnTable"><Arg ref="worktable"/></Effect>
    <Effect predicate="endEffector-has-no-heldObject" assert="false"><Arg ref="endeffector"/></Effect>
    <Effect predicate="endEffector-has-heldObject-kit"><Arg ref="endeffector"/><Arg ref="kit"/></Effect>
    <Effect predicate="kit-has-physicalLocation-refObject-endEffector"><Arg ref="kit"/><Arg ref="endeffector"/></Effect>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg ref="kit"/></CrclCommand>
    <CrclCommand command="SetEndEffector"><Arg value="0"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
  <RobotAction name="place-kit" description="put the held kit into the box of finished kits">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="kit" type="Kit"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="largeboxwithkits" type="LargeBoxWithKits"/>
    <Precondition functional="less-than"><Function name="quantity-of-kits-in-lbwk"><Arg ref="largeboxwithkits"/></Function><Function name="capacity-of-kits-in-lbwk"><Arg ref="largeboxwithkits"/></Function></Precondition>
    <Precondition predicate="robot-is-initialized"><Arg ref="robot"/></Precondition>
    <Precondition predicate="kit-has-physicalLocation-refObject-endEffector"><Arg ref="kit"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="endEffector-has-heldObject-kit"><Arg ref="endeffector"/><Arg ref="kit"/></Precondition>
    <Precondition predicate="endEffector-has-physicalLocation-refObject-robot"><Arg ref="endeffector"/><Arg ref="robot"/></Precondition>
    <Effect functional="increase"><Function name="quantity-of-kits-in-lbwk"><Arg ref="largeboxwithkits"/></Function><Value>1</Value></Effect>
    <Effect predicate="endEffector-has-heldObject-kit" assert="false"><Arg ref="endeffector"/><Arg ref="kit"/></Effect>
    <Effect predicate="endEffector-has-no-heldObject"><Arg ref="endeffector"/></Effect>
    <Effect predicate="kit-exists" assert="false"><Arg ref="kit"/></Effect>
    <Effect predicate="kit-has-physicalLocation-refObject-lbwk"><Arg ref="kit"/><Arg ref="largeboxwithkits"/></Effect>
    <Effect predicate="kit-has-physicalLocation-refObject-endEffector" assert="false"><Arg ref="kit"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="lbwk-has-kit"><Arg ref="largeboxwithkits"/><Arg ref="kit"/></Effect>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg ref="largeboxwithkits"/></CrclCommand>
    <CrclCommand command="SetEndEffector"><Arg value="1"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
</SkillDocument>
