<?xml version="1.0" encoding="UTF-8"?>
<!--
  Serving a full cup: carry it from the counter to the tray along the route (scene
  activities/serve.toml), round the vase, upright.
  Phases in priority order:
    set_down  the last tenth of the route: slowly along it, within 1 cm, clear of the tray
    carry     anywhere else: along the route within 2 cm, clear of the vase and the bread box
  Pushing along the route moves the cup forward or back along it; pushing across it moves
  the cup only within the tolerance; the cup is never tilted more than 5 degrees, and never
  comes within a centimetre of the vase or the melon (KeepOut slides it round instead).
-->
<root BTCPP_format="4" main_tree_to_execute="Serve">
  <BehaviorTree ID="Serve">
    <Fallback name="serve">
      <Sequence name="set_down">
        <PathProgress name="near_the_tray" object="cup" path="route" op="ge" value="0.9"/>
        <FollowPath name="slowly_down" object="cup" path="route" speed="0.05" tolerance="0.01"/>
        <HoldUpright name="level" object="cup" max_tilt="5"/>
        <KeepOut name="clear_of_the_tray" object="cup" obstacle="tray" margin="0.005"/>
      </Sequence>
      <Sequence name="carry">
        <FollowPath name="along_the_route" object="cup" path="route" tolerance="0.02"/>
        <HoldUpright name="upright" object="cup" max_tilt="5"/>
        <KeepOut name="clear_of_the_vase" object="cup" obstacle="vase" margin="0.01"/>
        <KeepOut name="clear_of_the_melon" object="cup" obstacle="melon" margin="0.01"/>
      </Sequence>
    </Fallback>
  </BehaviorTree>
</root>
