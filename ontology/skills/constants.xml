<?xml version="1.0" encoding="UTF-8"?>
<!-- The system memory locations of the kitting cell (section 2). SAFE is fixed in advance;
     the FOUND_* buffers are filled by vision actions and read by the robot action after them
     (late binding, section 3.2). -->
<SkillDocument xmlns="urn:kitfleet:skills" name="constants">
  <SystemConstant name="SAFE" valueType="Pose" value="0 0 0.5 0 0 0"
                  description="a pose clear of every fixture, where every motion starts and ends"/>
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
