<?xml version="1.0" encoding="UTF-8"?>
<!-- Vision actions of the kitting cell (Figure 7): each locates an object and binds its pose to a SystemConstant for the robot action after it (late binding). -->
<SkillDocument xmlns="urn:kitfleet:skills" name="vision-actions">
  <VisionAction name="look-for-endEffector-holder" description="locate a holder in the changing station">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="endeffectorholder" type="EndEffectorHolder"/>
    <Parameter name="endeffectorchangingstation" type="EndEffectorChangingStation"/>
    <Precondition predicate="endEffectorChangingStation-has-endEffectorHolder"><Arg ref="endeffectorchangingstation"/><Arg ref="endeffectorholder"/></Precondition>
    <Effect predicate="endEffectorHolder-is-found"><Arg ref="endeffectorholder"/></Effect>
    <VisionCommand primitive="locate-object" bind="FOUND_END_EFFECTOR_HOLDER"><Arg ref="endeffectorholder"/></VisionCommand>
  </VisionAction>
  <VisionAction name="look-for-endEffector" description="locate an end effector standing in its holder">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="endeffectorholder" type="EndEffectorHolder"/>
    <Precondition predicate="endEffectorHolder-has-endEffector"><Arg ref="endeffectorholder"/><Arg ref="endeffector"/></Precondition>
    <Effect predicate="endEffector-is-found"><Arg ref="endeffector"/></Effect>
    <VisionCommand primitive="locate-object" bind="FOUND_END_EFFECTOR"><Arg ref="endeffector"/></VisionCommand>
  </VisionAction>
  <VisionAction name="look-for-kitTray-holder" description="locate the box of empty kit trays">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="largeboxwithemptykittrays" type="LargeBoxWithEmptyKitTrays"/>
    <Precondition functional="greater-than"><Function name="quantity-of-kittrays-in-lbwekt"><Arg ref="largeboxwithemptykittrays"/></Function><Value>0</Value></Precondition>
    <Effect predicate="lbwekt-is-found"><Arg ref="largeboxwithemptykittrays"/></Effect>
    <VisionCommand primitive="locate-object" bind="FOUND_KIT_TRAY_HOLDER"><Arg ref="largeboxwithemptykittrays"/></VisionCommand>
  </VisionAction>
  <VisionAction name="look-for-kitTray" description="locate an empty kit tray of a SKU in its box">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="kittray" type="KitTray"/>
    <Parameter name="largeboxwithemptykittrays" type="LargeBoxWithEmptyKitTrays"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Precondition predicate="lbwekt-is-found"><Arg ref="largeboxwithemptykittrays"/></Precondition>
    <Precondition predicate="kitTray-has-physicalLocation-refObject-lbwekt"><Arg ref="kittray"/><Arg ref="largeboxwithemptykittrays"/></Precondition>
    <Precondition predicate="kitTray-has-skuObject-sku"><Arg ref="kittray"/><Arg ref="stockkeepingunit"/></Precondition>
    <Effect predicate="kitTray-is-found"><Arg ref="kittray"/></Effect>
    <VisionCommand primitive="locate-object" bind="FOUND_KIT_TRAY"><Arg ref="kittray"/></VisionCommand>
  </VisionAction>
  <VisionAction name="look-for-workTable" description="locate a free place on the work table">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="worktable" type="WorkTable"/>
    <Precondition predicate="workTable-has-no-objectOnTable"><Arg ref="worktable"/></Precondition>
    <Effect predicate="workTable-is-found"><Arg ref="worktable"/></Effect>
    <VisionCommand primitive="locate-object" bind="FOUND_WORK_TABLE"><Arg ref="worktable"/></VisionCommand>
  </VisionAction>
  <!-- NIST's look-for-part. -->
  <VisionAction name="look-for-part" description="locate the part to put into the kit next">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="part" type="Part"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Parameter name="kit" type="Kit"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Precondition functional="greater-than"><Function name="part-found-flag"/><Value>0</Value></Precondition>
    <Precondition predicate="endEffector-is-for-partSKU"><Arg ref="endeffector"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="endEffector-has-no-heldObject"><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="part-has-skuObject-sku"><Arg ref="part"/><Arg ref="stockkeepingunit"/></Precondition>
    <Precondition predicate="kit-exists"><Arg ref="kit"/></Precondition>
    <Precondition predicate="robot-has-endEffector"><Arg ref="robot"/><Arg ref="endeffector"/></Precondition>
    <Precondition predicate="endEffector-has-physicalLocation-refObject-robot"><Arg ref="endeffector"/><Arg ref="robot"/></Precondition>
    <Effect functional="decrease"><Function name="part-found-flag"/><Value>1</Value></Effect>
    <Effect predicate="part-is-found"><Arg ref="part"/></Effect>
    <VisionCommand primitive="locate-object" bind="FOUND_PART"><Arg ref="part"/></VisionCommand>
  </VisionAction>
  <!-- Figure 8's look-for-slot. The figure tests slot-found-flag = 1 and sets it to 0, the same as place-part, which would let neither ever run after the other; kitfleet reads it as the producer: it tests 0 and sets 1, and place-part consumes the slot. The flag alone cannot say for which SKU the slot was found, so slot-is-found records that too. -->
  <VisionAction name="look-for-slot" description="locate the free slot of the kit for the held part's SKU">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Parameter name="kit" type="Kit"/>
    <Precondition predicate="kit-exists"><Arg ref="kit"/></Precondition>
    <Precondition functional="equal-to"><Function name="slot-found-flag"/><Value>0</Value></Precondition>
    <Precondition functional="less-than"><Function name="quantity-of-parts-in-kit"><Arg ref="stockkeepingunit"/><Arg ref="kit"/></Function><Function name="capacity-of-parts-in-kit"><Arg ref="stockkeepingunit"/><Arg ref="kit"/></Function></Precondition>
    <Effect functional="set-value"><Function name="slot-found-flag"/><Value>1</Value></Effect>
    <Effect predicate="slot-is-found"><Arg ref="kit"/><Arg ref="stockkeepingunit"/></Effect>
    <VisionCommand primitive="locate-slot" bind="FOUND_SLOT"><Arg ref="kit"/><Arg ref="stockkeepingunit"/></VisionCommand>
  </VisionAction>
</SkillDocument>
