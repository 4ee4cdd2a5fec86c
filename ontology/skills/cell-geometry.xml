<?xml version="1.0" encoding="UTF-8"?>
<!-- Corrections, as overrides, to shipped definitions that cannot hold on measured geometry.
     They are kept apart from isrs.xml, predicates.xml and robot-actions.xml so that those stay
     the paper's Figure 7-10 text, and what a sensing cell needs on top of it is in one place.
     - In-Contact-With as shipped (EC on some plane) also holds of objects far apart whose
       shadows touch on one plane (a neighbouring part 20 cm away); the guard "no plane DC"
       makes it mean touching (cell-agent/tests/spatial_skill_exprs.rs pins the difference).
     - Partially-In-And-In-Contact-With as shipped (Partially-In, which needs PO on xz or yz,
       AND In-Contact-With, which needs EC on a plane) is unsatisfiable for an object inside
       another's footprint: with both nested in xy, every vertical plane is PO or EC alike.
       An end effector standing in its holder is inside the holder's footprint, above its
       centre, and touching or sunk into it on both vertical planes.
     - workTable-has-objectOnTable-kitTray and kitTray-has-physicalLocation-refObject-workTable
       mean "a bare tray, not yet a kit, on the table": create-kit deletes them while the tray
       stays where it is, so sensing alone cannot verify that effect. They are recorded by the
       world model and sensed: they hold when both say so.
     - detach-endEffector as shipped lets the planner leave an effector in a holder that
       already has one, which no cell can do; endEffectorHolder-is-empty, sensed, is required
       by detach and made true by attach. -->
<SkillDocument xmlns="urn:kitfleet:skills" name="cell-geometry">
  <MeasurableRelation name="In-Contact-With" override="true">
    <Parameter name="RelationInContactWithP1" type="SolidObject"/>
    <TargetParameter name="RelationInContactWithP2" type="SolidObject"/>
    <And>
      <Or>
        <RCC8 relation="EC" plane="xy"/>
        <RCC8 relation="EC" plane="xz"/>
        <RCC8 relation="EC" plane="yz"/>
      </Or>
      <Not><Or>
        <RCC8 relation="DC" plane="xy"/>
        <RCC8 relation="DC" plane="xz"/>
        <RCC8 relation="DC" plane="yz"/>
      </Or></Not>
    </And>
  </MeasurableRelation>
  <MeasurableRelation name="Partially-In-And-In-Contact-With" override="true">
    <Parameter name="inner" type="SolidObject"/>
    <TargetParameter name="outer" type="SolidObject"/>
    <And>
      <Direction axis="z" sign="+"/>
      <Or>
        <RCC8 relation="EQ" plane="xy"/>
        <RCC8 relation="TPP" plane="xy"/>
        <RCC8 relation="NTPP" plane="xy"/>
      </Or>
      <Or><RCC8 relation="EC" plane="xz"/><RCC8 relation="PO" plane="xz"/><RCC8 relation="TPPi" plane="xz"/><RCC8 relation="NTPPi" plane="xz"/></Or>
      <Or><RCC8 relation="EC" plane="yz"/><RCC8 relation="PO" plane="yz"/><RCC8 relation="TPPi" plane="yz"/><RCC8 relation="NTPPi" plane="yz"/></Or>
    </And>
  </MeasurableRelation>
  <Predicate name="workTable-has-objectOnTable-kitTray" override="true" description="?worktable has the bare ?kittray on top of it">
    <Parameter name="worktable" type="WorkTable"/>
    <Parameter name="kittray" type="KitTray"/>
    <Definition><And><WorldModel/><Relation name="On-Top-Of-With-Contact"><Arg ref="kittray"/><Arg ref="worktable"/></Relation></And></Definition>
  </Predicate>
  <Predicate name="kitTray-has-physicalLocation-refObject-workTable" override="true" description="the bare ?kittray is on ?worktable">
    <Parameter name="kittray" type="KitTray"/>
    <Parameter name="worktable" type="WorkTable"/>
    <Definition><And><WorldModel/><Relation name="On-Top-Of-With-Contact"><Arg ref="kittray"/><Arg ref="worktable"/></Relation></And></Definition>
  </Predicate>
  <Predicate name="endEffectorHolder-is-empty" description="no end effector stands in ?endeffectorholder">
    <Parameter name="endeffectorholder" type="EndEffectorHolder"/>
    <Definition><Not><Relation name="Partially-In-And-In-Contact-With"><Arg any="EndEffector"/><Arg ref="endeffectorholder"/></Relation></Not></Definition>
  </Predicate>
  <RobotAction name="attach-endEffector" override="true" description="pick up an end effector from its holder in the changing station">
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
    <Effect predicate="endEffectorHolder-is-empty"><Arg ref="endeffectorholder"/></Effect>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="FOUND_END_EFFECTOR"/></CrclCommand>
    <CrclCommand command="CloseToolChanger"/>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
  <RobotAction name="detach-endEffector" override="true" description="leave the end effector in a holder of the changing station">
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
    <Precondition predicate="endEffectorHolder-is-empty"><Arg ref="endeffectorholder"/></Precondition>
    <Effect predicate="endEffectorHolder-has-endEffector"><Arg ref="endeffectorholder"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="robot-has-endEffector" assert="false"><Arg ref="robot"/><Arg ref="endeffector"/></Effect>
    <Effect predicate="endEffector-has-physicalLocation-refObject-endEffectorHolder"><Arg ref="endeffector"/><Arg ref="endeffectorholder"/></Effect>
    <Effect predicate="robot-has-no-endEffector"><Arg ref="robot"/></Effect>
    <Effect predicate="endEffector-has-physicalLocation-refObject-robot" assert="false"><Arg ref="endeffector"/><Arg ref="robot"/></Effect>
    <Effect predicate="endEffectorHolder-is-empty" assert="false"><Arg ref="endeffectorholder"/></Effect>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
    <CrclCommand command="MoveTo"><Arg constant="FOUND_END_EFFECTOR_HOLDER"/></CrclCommand>
    <CrclCommand command="OpenToolChanger"/>
    <CrclCommand command="MoveTo"><Arg constant="SAFE"/></CrclCommand>
  </RobotAction>
</SkillDocument>
