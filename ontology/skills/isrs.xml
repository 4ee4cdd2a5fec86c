<?xml version="1.0" encoding="UTF-8"?>
<!-- Intermediate State Relations (section 4.1). The measurable ones restate NIST's RCC-8 sets
     (soap.owl, soapInstances-gearbox SQL) on the paper's planes xy, xz and yz. -->
<SkillDocument xmlns="urn:kitfleet:skills" name="isrs">

  <!-- Section 4.1.1 and Figure 10: x-EC or y-EC or z-EC. -->
  <MeasurableRelation name="In-Contact-With">
    <Parameter name="RelationInContactWithP1" type="SolidObject"/>
    <TargetParameter name="RelationInContactWithP2" type="SolidObject"/>
    <!-- Section 4.1.1's x-EC or y-EC or z-EC, read on the planes. A plane projection drops one
         axis, so objects apart along that axis can still touch on it: contact also needs the
         regions to meet on every plane (no plane DC). -->
    <And>
      <Or>
        <RCC8 relation="EC" plane="xy"/>
        <RCC8 relation="EC" plane="xz"/>
        <RCC8 relation="EC" plane="yz"/>
      </Or>
      <Not>
        <Or>
          <RCC8 relation="DC" plane="xy"/>
          <RCC8 relation="DC" plane="xz"/>
          <RCC8 relation="DC" plane="yz"/>
        </Or>
      </Not>
    </And>
  </MeasurableRelation>

  <!-- soap.owl Contained_In: a proper part on every plane. -->
  <MeasurableRelation name="Contained-In">
    <Parameter name="inner" type="SolidObject"/>
    <TargetParameter name="outer" type="SolidObject"/>
    <And>
      <Or><RCC8 relation="TPP" plane="xy"/><RCC8 relation="NTPP" plane="xy"/></Or>
      <Or><RCC8 relation="TPP" plane="xz"/><RCC8 relation="NTPP" plane="xz"/></Or>
      <Or><RCC8 relation="TPP" plane="yz"/><RCC8 relation="NTPP" plane="yz"/></Or>
    </And>
  </MeasurableRelation>

  <!-- NIST RCC8-OnTopWithContact: touching from above, overlapping in xy. -->
  <MeasurableRelation name="On-Top-Of-With-Contact">
    <Parameter name="top" type="SolidObject"/>
    <TargetParameter name="bottom" type="SolidObject"/>
    <And>
      <Direction axis="z" sign="+"/>
      <Or><RCC8 relation="EC" plane="xz"/><RCC8 relation="EC" plane="yz"/></Or>
      <Or>
        <RCC8 relation="EQ" plane="xy"/>
        <RCC8 relation="PO" plane="xy"/>
        <RCC8 relation="TPP" plane="xy"/>
        <RCC8 relation="NTPP" plane="xy"/>
        <RCC8 relation="TPPi" plane="xy"/>
        <RCC8 relation="NTPPi" plane="xy"/>
      </Or>
    </And>
  </MeasurableRelation>

  <!-- soap.owl Partially_In: inside in xy, sticking out above. -->
  <MeasurableRelation name="Partially-In">
    <Parameter name="inner" type="SolidObject"/>
    <TargetParameter name="outer" type="SolidObject"/>
    <And>
      <Direction axis="z" sign="+"/>
      <Or><RCC8 relation="TPP" plane="xy"/><RCC8 relation="NTPP" plane="xy"/></Or>
      <Or><RCC8 relation="PO" plane="xz"/><RCC8 relation="PO" plane="yz"/></Or>
    </And>
  </MeasurableRelation>

  <!-- soap.owl Partiall_In_And_In_Contact_With, as an AND join. -->
  <RecursiveRelation name="Partially-In-And-In-Contact-With" join="AND">
    <Parameter name="inner" type="SolidObject"/>
    <TargetParameter name="outer" type="SolidObject"/>
    <Relation name="Partially-In"><Arg ref="inner"/><Arg ref="outer"/></Relation>
    <Relation name="In-Contact-With"><Arg ref="inner"/><Arg ref="outer"/></Relation>
  </RecursiveRelation>

  <!-- A part sits in a tray or kit whether it is sunk in or stands proud of it. -->
  <RecursiveRelation name="Contained-Or-Partially-In" join="OR">
    <Parameter name="inner" type="SolidObject"/>
    <TargetParameter name="outer" type="SolidObject"/>
    <Relation name="Contained-In"><Arg ref="inner"/><Arg ref="outer"/></Relation>
    <Relation name="Partially-In-And-In-Contact-With"><Arg ref="inner"/><Arg ref="outer"/></Relation>
  </RecursiveRelation>

  <!-- Observable ISRs (section 4.2), answered by vision. -->
  <ObservableRelation name="MatchSKU" observable="MatchSKU">
    <Parameter name="object" type="SolidObject"/>
    <TargetParameter name="sku" type="StockKeepingUnit"/>
  </ObservableRelation>

  <ObservableRelation name="Is-Present" observable="IsPresent">
    <Parameter name="object" type="SolidObject"/>
  </ObservableRelation>

  <ObservableRelation name="Quality-Ok" observable="QualityOk">
    <Parameter name="object" type="SolidObject"/>
  </ObservableRelation>

  <ObservableRelation name="Is-Flipped" observable="IsFlipped">
    <Parameter name="object" type="SolidObject"/>
  </ObservableRelation>

  <!-- Figure 10 and Equation 2: MatchSKU(In-Contact-With(endeffector), sku). In-Contact-With
       is cycled over every object in the cell; exactly one object in contact must come back,
       and its SKU is compared with the target. -->
  <RecursiveRelation name="RelationMatchSKU" join="PARAMETER">
    <Parameter name="RelationMatchSKUP1" type="EndEffector"/>
    <TargetParameter name="RelationMatchSKUP2" type="StockKeepingUnit"/>
    <Relation name="MatchSKU"><Arg ref="RelationMatchSKUP2"/></Relation>
    <Relation name="In-Contact-With"><Arg ref="RelationMatchSKUP1"/></Relation>
  </RecursiveRelation>
</SkillDocument>
