<?xml version="1.0" encoding="UTF-8"?>
<!-- The system memory locations of the kitting cell (section 2). SAFE is fixed in advance;
     the FOUND_* buffers are filled by vision actions and read by the robot action after them
     (late binding, section 3.2). -->
<SkillDocument xmlns="urn:kitfleet:skills" name="constants">
  <!-- The sensing tolerance measurable ISRs are decided within (ontology::skill::tolerance):
       k = 3.7 for a camera of 2 mm per axis and 5 mrad, at most 1 false alarm in 1,000
       checks. POSITION_TOLERANCE = k * sqrt(2) * 2 mm, ORIENTATION_TOLERANCE = k * 5 mrad. -->
  <SystemConstant name="POSITION_TOLERANCE" valueType="Real" value="10.5" unit="mm"
                  description="band on the separation of two sensed boundaries"/>
  <SystemConstant name="ORIENTATION_TOLERANCE" valueType="Real" value="18.5" unit="mrad"
                  description="band on a sensed body's orientation"/>
  <!-- Cardinal directions compare centres, which a turn does not move: their offset is off by
       sqrt(2) * 2 mm. DIRECTION_TOLERANCE <= d - 3.48 * sqrt(2) * 2 mm for the smallest offset d
       a skill reads (an end effector on its holder's 1 mm plate, d = 12 mm): at most 2.2 mm. -->
  <SystemConstant name="DIRECTION_TOLERANCE" valueType="Real" value="2" unit="mm"
                  description="band within which two sensed centres count as level along an axis"/>
  <!-- ARIAC's final kit check (ontology::skill::tolerance): a part within SLOT_TOLERANCE of
       its slot, over the mean of KIT_CHECK_SIGHTINGS sightings. Eight sightings of a 2 mm
       camera pass a good kit and fail a part 1 cm off, each at most once in 1,000. -->
  <SystemConstant name="SLOT_TOLERANCE" valueType="Real" value="6" unit="mm"
                  description="how far a finished kit's part may lie from its design's slot"/>
  <SystemConstant name="KIT_CHECK_SIGHTINGS" valueType="Integer" value="8"
                  description="sightings the final kit check averages"/>
  <SystemConstant name="SAFE" valueType="Pose" value="0 0 0.5 0 0 0"
                  description="a pose clear of every fixture, where every motion starts and ends"/>
  <!-- Where recovery sets aside a part that must not go into a kit (flipped, faulty): a
       clear patch of floor beside the cell, in reach, under nothing. -->
  <SystemConstant name="REJECT_LOCATION" valueType="Pose" value="0.5 -0.5 0.3 0 0 0"
                  description="where a rejected part is put down"/>
  <SystemConstant name="FOUND_SLOT" valueType="Pose" description="the kit slot located by look-for-slot"/>
  <SystemConstant name="FOUND_PART" valueType="Pose" description="the part located by look-for-part"/>
  <SystemConstant name="FOUND_END_EFFECTOR" valueType="Pose" description="the end effector located by look-for-endEffector"/>
  <SystemConstant name="FOUND_END_EFFECTOR_HOLDER" valueType="Pose" description="the holder located by look-for-endEffector-holder"/>
  <SystemConstant name="FOUND_KIT_TRAY_HOLDER" valueType="Pose" description="the box of empty kit trays located by look-for-kitTray-holder"/>
  <SystemConstant name="FOUND_KIT_TRAY" valueType="Pose" description="the kit tray located by look-for-kitTray"/>
  <SystemConstant name="FOUND_WORK_TABLE" valueType="Pose" description="the free place on the work table located by look-for-workTable"/>
  <SystemConstant name="SLOT_FOUND" valueType="Integer" value="0" description="1 while FOUND_SLOT holds a slot not yet filled"/>
  <SystemConstant name="PART_FOUND" valueType="Integer" value="1" description="NIST's part-found-flag"/>
  <SystemConstant name="PART_QUALITY_OK" valueType="Boolean" description="the result of the last quality check"/>
</SkillDocument>
