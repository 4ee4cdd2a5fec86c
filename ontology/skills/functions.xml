<?xml version="1.0" encoding="UTF-8"?>
<!-- Numeric fluents that the functional predicates test and update (NIST's functions, plus
     the paper's slot-found-flag of Figure 8). -->
<SkillDocument xmlns="urn:kitfleet:skills" name="functions">
  <Function name="capacity-of-kits-in-lbwk" description="capacity of kits that ?lbwk can have">
    <Parameter name="largeboxwithkits" type="LargeBoxWithKits"/>
  </Function>
  <Function name="quantity-of-kits-in-lbwk" description="quantity of kits in ?lbwk">
    <Parameter name="largeboxwithkits" type="LargeBoxWithKits"/>
  </Function>
  <Function name="part-found-flag" description="flag set to 0 when a part is not found and to 1 when a part is found" constant="PART_FOUND"/>
  <Function name="capacity-of-parts-in-kit" description="capacity of parts of a certain ?sku that ?kit can have">
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Parameter name="kit" type="Kit"/>
  </Function>
  <Function name="current-quantity-of-parts-in-kit" description="current quantity of parts in ?kit">
    <Parameter name="kit" type="Kit"/>
  </Function>
  <Function name="quantity-of-parts-in-partstray" description="quantity of parts in ?partsTray">
    <Parameter name="partstray" type="PartsTray"/>
  </Function>
  <Function name="quantity-of-kittrays-in-lbwekt" description="quantity of kit trays in ?lbwekt">
    <Parameter name="largeboxwithemptykittrays" type="LargeBoxWithEmptyKitTrays"/>
  </Function>
  <Function name="quantity-of-parts-in-kit" description="quantity of parts with ?sku in ?kit">
    <Parameter name="stockkeepingunit" type="StockKeepingUnit"/>
    <Parameter name="kit" type="Kit"/>
  </Function>
  <Function name="final-quantity-of-parts-in-kit" description="final quantity of parts in ?kit">
    <Parameter name="kit" type="Kit"/>
  </Function>
  <Function name="slot-found-flag" description="1 while FOUND_SLOT holds a slot not yet filled (Figure 8)" constant="SLOT_FOUND" initial="0"/>
</SkillDocument>
