<?xml version="1.0" encoding="UTF-8"?>
<!-- The PDDL predicates of the kitting skill set, each defined as a composition of ISRs
     (section 4.1). Names and meanings are NIST's (PDDLplans/domain-kitting.pddl) where they
     exist; endEffector-has-heldObject is the paper's Equation 1; the *-is-found predicates
     and robot-is-initialized are kitfleet's, for the Figure 7 actions NIST's domain lacks.
     Bound: a vision action stored the object's pose in a SystemConstant. WorldModel: the
     execution world model records the fact (static ontology facts and bookkeeping). -->
<SkillDocument xmlns="urn:kitfleet:skills" name="predicates">
  <Predicate name="endEffector-has-heldObject" description="?endeffector holds an object of ?stockkeepingunit (Equation 1)">
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Definition><Relation name="RelationMatchSKU"><Arg ref="endeffector"/><Arg ref="stockkeepingunit"/></Relation></Definition>
  </Predicate>
  <Predicate name="part-has-physicalLocation-refObject-endEffector" description="?part is held by ?endeffector">
    <Parameter name="part" type="Part"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Definition><Relation name="In-Contact-With"><Arg ref="part"/><Arg ref="endeffector"/></Relation></Definition>
  </Predicate>
  <Predicate name="partsVessel-has-part" description="?partsTray contains ?part">
    <Parameter name="partstray" type="PartsTray"/>
    <Parameter name="part" type="Part"/>
    <Definition><Relation name="Contained-Or-Partially-In"><Arg ref="part"/><Arg ref="partstray"/></Relation></Definition>
  </Predicate>
  <Predicate name="part-has-skuObject-sku" description="?part has ?sku">
    <Parameter name="part" type="Part"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Definition><Relation name="MatchSKU"><Arg ref="part"/><Arg ref="stockkeepingunit"/></Relation></Definition>
  </Predicate>
  <Predicate name="robot-has-no-endEffector" description="?robot has no end effector">
    <Parameter name="robot" type="Robot"/>
    <Definition><Not><Relation name="In-Contact-With"><Arg ref="robot"/><Arg any="EndEffector"/></Relation></Not></Definition>
  </Predicate>
  <Predicate name="endEffector-has-heldObject-kit" description="?endeffector is holding ?kit">
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="kit" type="Kit"/>
    <Definition><Relation name="In-Contact-With"><Arg ref="endeffector"/><Arg ref="kit"/></Relation></Definition>
  </Predicate>
  <Predicate name="kitTray-has-physicalLocation-refObject-endEffector" description="?kittray is held by ?endeffector">
    <Parameter name="kittray" type="KitTray"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Definition><Relation name="In-Contact-With"><Arg ref="kittray"/><Arg ref="endeffector"/></Relation></Definition>
  </Predicate>
  <Predicate name="endEffectorHolder-has-endEffector" description="?endeffectorholder is holding ?endeffector">
    <Parameter name="endeffectorholder" type="EndEffectorHolder"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Definition><Relation name="Partially-In-And-In-Contact-With"><Arg ref="endeffector"/><Arg ref="endeffectorholder"/></Relation></Definition>
  </Predicate>
  <Predicate name="endEffector-is-for-kitTraySKU" description="?endEffector is for handling kit trays that have ?sku">
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Definition><WorldModel/></Definition>
  </Predicate>
  <Predicate name="part-has-physicalLocation-refObject-partsTray" description="?part is in ?partsTray">
    <Parameter name="part" type="Part"/>
    <Parameter name="partstray" type="PartsTray"/>
    <Definition><Relation name="Contained-Or-Partially-In"><Arg ref="part"/><Arg ref="partstray"/></Relation></Definition>
  </Predicate>
  <Predicate name="workTable-has-no-objectOnTable" description="?worktable has nothing on top of it">
    <Parameter name="worktable" type="WorkTable"/>
    <Definition><And><Not><Relation name="On-Top-Of-With-Contact"><Arg any="KitTray"/><Arg ref="worktable"/></Relation></Not><Not><Relation name="On-Top-Of-With-Contact"><Arg any="Kit"/><Arg ref="worktable"/></Relation></Not></And></Definition>
  </Predicate>
  <Predicate name="kitTray-has-physicalLocation-refObject-workTable" description="?kittray is on ?worktable">
    <Parameter name="kittray" type="KitTray"/>
    <Parameter name="worktable" type="WorkTable"/>
    <Definition><Relation name="On-Top-Of-With-Contact"><Arg ref="kittray"/><Arg ref="worktable"/></Relation></Definition>
  </Predicate>
  <Predicate name="endEffector-is-for-partSKU" description="?endEffector is for handling parts that have ?sku">
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Definition><WorldModel/></Definition>
  </Predicate>
  <Predicate name="endEffector-has-physicalLocation-refObject-endEffectorHolder" description="?endeffector is located in ?endEffectorHolder">
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="endeffectorholder" type="EndEffectorHolder"/>
    <Definition><Relation name="Partially-In-And-In-Contact-With"><Arg ref="endeffector"/><Arg ref="endeffectorholder"/></Relation></Definition>
  </Predicate>
  <Predicate name="kit-has-kitTray" description="?kit has ?kittray">
    <Parameter name="kit" type="Kit"/>
    <Parameter name="kittray" type="KitTray"/>
    <Definition><WorldModel/></Definition>
  </Predicate>
  <Predicate name="lbwk-has-kit" description="?lbwk contains ?kit">
    <Parameter name="largeboxwithkits" type="LargeBoxWithKits"/>
    <Parameter name="kit" type="Kit"/>
    <Definition><Relation name="Contained-In"><Arg ref="kit"/><Arg ref="largeboxwithkits"/></Relation></Definition>
  </Predicate>
  <Predicate name="workTable-has-objectOnTable-kit" description="?worktable has ?kit on top of it">
    <Parameter name="worktable" type="WorkTable"/>
    <Parameter name="kit" type="Kit"/>
    <Definition><Relation name="On-Top-Of-With-Contact"><Arg ref="kit"/><Arg ref="worktable"/></Relation></Definition>
  </Predicate>
  <Predicate name="workTable-has-objectOnTable-kitTray" description="?worktable has ?kitTray on top of it">
    <Parameter name="worktable" type="WorkTable"/>
    <Parameter name="kittray" type="KitTray"/>
    <Definition><Relation name="On-Top-Of-With-Contact"><Arg ref="kittray"/><Arg ref="worktable"/></Relation></Definition>
  </Predicate>
  <Predicate name="endEffector-has-physicalLocation-refObject-robot" description="?endeffector is attached to ?robot">
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="robot" type="Robot"/>
    <Definition><Relation name="In-Contact-With"><Arg ref="endeffector"/><Arg ref="robot"/></Relation></Definition>
  </Predicate>
  <!-- ARIAC's flipped-part rule: only an upright part goes into a kit. A workstation file
       states nominal poses, so in a file every placed part is upright; a cell asks vision. -->
  <Predicate name="part-is-upright" description="?part rests the right way up">
    <Parameter name="part" type="Part"/>
    <Definition><Not><Relation name="Is-Flipped"><Arg ref="part"/></Relation></Not></Definition>
  </Predicate>
  <!-- A part ARIAC's rules keep out of a kit. No file states it, so only a plan from the
       sensed state (a recovery) can set a part aside. -->
  <Predicate name="part-is-unfit" description="?part is upside down or failed its quality check">
    <Parameter name="part" type="Part"/>
    <Definition><Or><Relation name="Is-Flipped"><Arg ref="part"/></Relation><Not><Relation name="Quality-Ok"><Arg ref="part"/></Relation></Not></Or></Definition>
  </Predicate>
  <!-- A part that fell: in no parts tray, no kit tray and no gripper. No file states it (a
       dropped part exists only in a sensed world), so only a replan from sensing uses it. -->
  <Predicate name="part-is-loose" description="?part lies outside every tray and gripper">
    <Parameter name="part" type="Part"/>
    <Definition><And><Not><Relation name="Contained-Or-Partially-In"><Arg ref="part"/><Arg any="PartsTray"/></Relation></Not><Not><Relation name="Contained-Or-Partially-In"><Arg ref="part"/><Arg any="KitTray"/></Relation></Not><Not><Relation name="In-Contact-With"><Arg ref="part"/><Arg any="EndEffector"/></Relation></Not></And></Definition>
  </Predicate>
  <Predicate name="part-is-found" description="?part is found">
    <Parameter name="part" type="Part"/>
    <Definition><Bound constant="FOUND_PART" ref="part"/></Definition>
  </Predicate>
  <Predicate name="kitTray-has-physicalLocation-refObject-lbwekt" description="?kittray is located in ?lbwekt">
    <Parameter name="kittray" type="KitTray"/>
    <Parameter name="largeboxwithemptykittrays" type="LargeBoxWithEmptyKitTrays"/>
    <Definition><Relation name="Contained-In"><Arg ref="kittray"/><Arg ref="largeboxwithemptykittrays"/></Relation></Definition>
  </Predicate>
  <Predicate name="kit-has-physicalLocation-refObject-workTable" description="?kit is on ?worktable">
    <Parameter name="kit" type="Kit"/>
    <Parameter name="worktable" type="WorkTable"/>
    <Definition><Relation name="On-Top-Of-With-Contact"><Arg ref="kit"/><Arg ref="worktable"/></Relation></Definition>
  </Predicate>
  <Predicate name="kitTray-has-skuObject-sku" description="?kittray has ?sku">
    <Parameter name="kittray" type="KitTray"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Definition><Relation name="MatchSKU"><Arg ref="kittray"/><Arg ref="stockkeepingunit"/></Relation></Definition>
  </Predicate>
  <Predicate name="endEffectorChangingStation-has-endEffectorHolder" description="?changingstation contains ?endeffectorholder">
    <Parameter name="endeffectorchangingstation" type="EndEffectorChangingStation"/>
    <Parameter name="endeffectorholder" type="EndEffectorHolder"/>
    <Definition><Relation name="Contained-In"><Arg ref="endeffectorholder"/><Arg ref="endeffectorchangingstation"/></Relation></Definition>
  </Predicate>
  <Predicate name="kitTray-has-physicalLocation-refObject-kit" description="?kittray is related to ?kit">
    <Parameter name="kittray" type="KitTray"/>
    <Parameter name="kit" type="Kit"/>
    <Definition><WorldModel/></Definition>
  </Predicate>
  <Predicate name="kit-has-physicalLocation-refObject-lbwk" description="?kit is located in ?lbwk">
    <Parameter name="kit" type="Kit"/>
    <Parameter name="largeboxwithkits" type="LargeBoxWithKits"/>
    <Definition><Relation name="Contained-In"><Arg ref="kit"/><Arg ref="largeboxwithkits"/></Relation></Definition>
  </Predicate>
  <Predicate name="endEffector-has-no-heldObject" description="?endeffector is not holding any object">
    <Parameter name="endeffector" type="EndEffector"/>
    <Definition><And><Not><Relation name="In-Contact-With"><Arg ref="endeffector"/><Arg any="Part"/></Relation></Not><Not><Relation name="In-Contact-With"><Arg ref="endeffector"/><Arg any="KitTray"/></Relation></Not><Not><Relation name="In-Contact-With"><Arg ref="endeffector"/><Arg any="Kit"/></Relation></Not></And></Definition>
  </Predicate>
  <Predicate name="kit-exists" description="?kit exists">
    <Parameter name="kit" type="Kit"/>
    <Definition><WorldModel/></Definition>
  </Predicate>
  <Predicate name="part-has-physicalLocation-refObject-kit" description="?part is in ?kit">
    <Parameter name="part" type="Part"/>
    <Parameter name="kit" type="Kit"/>
    <Definition><Relation name="Contained-Or-Partially-In"><Arg ref="part"/><Arg ref="kit"/></Relation></Definition>
  </Predicate>
  <Predicate name="endEffector-has-heldObject-kitTray" description="?endeffector is holding ?kittray">
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="kittray" type="KitTray"/>
    <Definition><Relation name="In-Contact-With"><Arg ref="endeffector"/><Arg ref="kittray"/></Relation></Definition>
  </Predicate>
  <Predicate name="endEffector-has-heldObject-part" description="?endeffector is holding ?part">
    <Parameter name="endeffector" type="EndEffector"/>
    <Parameter name="part" type="Part"/>
    <Definition><Relation name="In-Contact-With"><Arg ref="endeffector"/><Arg ref="part"/></Relation></Definition>
  </Predicate>
  <Predicate name="endEffectorHolder-has-physicalLocation-refObject-changingStation" description="?endeffectorholder is located in ?changingstation">
    <Parameter name="endeffectorholder" type="EndEffectorHolder"/>
    <Parameter name="endeffectorchangingstation" type="EndEffectorChangingStation"/>
    <Definition><Relation name="Contained-In"><Arg ref="endeffectorholder"/><Arg ref="endeffectorchangingstation"/></Relation></Definition>
  </Predicate>
  <Predicate name="kit-has-physicalLocation-refObject-endEffector" description="?kit is held by ?endeffector">
    <Parameter name="kit" type="Kit"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Definition><Relation name="In-Contact-With"><Arg ref="kit"/><Arg ref="endeffector"/></Relation></Definition>
  </Predicate>
  <Predicate name="robot-has-endEffector" description="?robot is equipped with ?endeffector">
    <Parameter name="robot" type="Robot"/>
    <Parameter name="endeffector" type="EndEffector"/>
    <Definition><Relation name="In-Contact-With"><Arg ref="robot"/><Arg ref="endeffector"/></Relation></Definition>
  </Predicate>
  <Predicate name="robot-is-initialized" description="?robot has been initialized by init-robot">
    <Parameter name="robot" type="Robot"/>
    <Definition><WorldModel/></Definition>
  </Predicate>
  <Predicate name="endEffector-is-found" description="FOUND_END_EFFECTOR holds the pose of ?endeffector">
    <Parameter name="endeffector" type="EndEffector"/>
    <Definition><Bound constant="FOUND_END_EFFECTOR" ref="endeffector"/></Definition>
  </Predicate>
  <Predicate name="endEffectorHolder-is-found" description="FOUND_END_EFFECTOR_HOLDER holds the pose of ?endeffectorholder">
    <Parameter name="endeffectorholder" type="EndEffectorHolder"/>
    <Definition><Bound constant="FOUND_END_EFFECTOR_HOLDER" ref="endeffectorholder"/></Definition>
  </Predicate>
  <Predicate name="lbwekt-is-found" description="FOUND_KIT_TRAY_HOLDER holds the pose of ?lbwekt">
    <Parameter name="largeboxwithemptykittrays" type="LargeBoxWithEmptyKitTrays"/>
    <Definition><Bound constant="FOUND_KIT_TRAY_HOLDER" ref="largeboxwithemptykittrays"/></Definition>
  </Predicate>
  <Predicate name="kitTray-is-found" description="FOUND_KIT_TRAY holds the pose of ?kittray">
    <Parameter name="kittray" type="KitTray"/>
    <Definition><Bound constant="FOUND_KIT_TRAY" ref="kittray"/></Definition>
  </Predicate>
  <Predicate name="workTable-is-found" description="FOUND_WORK_TABLE holds a free place on ?worktable">
    <Parameter name="worktable" type="WorkTable"/>
    <Definition><Bound constant="FOUND_WORK_TABLE" ref="worktable"/></Definition>
  </Predicate>
  <Predicate name="slot-is-found" description="FOUND_SLOT holds a free slot of ?kit for a part of ?stockkeepingunit">
    <Parameter name="kit" type="Kit"/>
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Definition><Bound constant="FOUND_SLOT" ref="kit"/></Definition>
  </Predicate>
</SkillDocument>
