<?xml version="1.0" encoding="UTF-8"?>
<!--
  Pouring into the cup meant, one of one to three, past an obstacle (scene
  activities/pour_any.toml; the study's randomised scenes, docs/design.md §16). The tree is not
  told which cup: InferGoal infers it from the input and writes {goal}. Written for three cups
  and an obstacle; in a scene with fewer, the study leaves out what names an absent object
  (docs/design.md §16). Phases in priority order:
    approach   sure of the goal (p >= 0.8), upright, 0.22-0.30 m from it, and more than 8 cm
               clear of the obstacle: only along the line to the goal
    position   upright, 0.14-0.22 m from the goal: move freely, to put the bottle where it pours
    pour       tilted (> 5 deg): only tip further or back, about the bottle's centre
    tip        sure of the goal, upright and nearer than 0.14 m: pushing towards it tips
    free       anywhere else (far, unsure, beside the obstacle): move freely
  InferGoal is the first node of the first phase, so {goal} is written on every tick before any
  node reads it. Every phase keeps the bottle 5 mm clear of every cup and of the obstacle.
  The thresholds were chosen on development scenes (phast eval seed 100, random:16, three
  participants per operator, joystick and bci) among eleven variants, never on the study's.
-->
<root BTCPP_format="4" main_tree_to_execute="PourAny">
  <BehaviorTree ID="PourAny">
    <Fallback name="pour_any">
      <Sequence name="approach">
        <InferGoal name="sure_of_the_goal" object="bottle" candidates="cup_a,cup_b,cup_c" output="{goal}" confidence="0.8"/>
        <Distance name="near_the_goal" a="bottle" b="{goal}" op="le" value="0.30"/>
        <Distance name="not_close" a="bottle" b="{goal}" op="ge" value="0.22"/>
        <Tilt name="upright" object="bottle" op="le" value="5"/>
        <Clearance name="clear_of_the_obstacle" object="bottle" obstacle="obstacle" op="gt" value="0.08"/>
        <ProjectToLine name="project_to_goal" object="bottle" target="{goal}"/>
        <KeepOut name="clear_of_cup_a_1" object="bottle" obstacle="cup_a" margin="0.005"/>
        <KeepOut name="clear_of_cup_b_1" object="bottle" obstacle="cup_b" margin="0.005"/>
        <KeepOut name="clear_of_cup_c_1" object="bottle" obstacle="cup_c" margin="0.005"/>
        <KeepOut name="clear_of_obstacle_1" object="bottle" obstacle="obstacle" margin="0.005"/>
      </Sequence>
      <Sequence name="position">
        <Distance name="near_enough" a="bottle" b="{goal}" op="lt" value="0.22"/>
        <Distance name="not_yet_close" a="bottle" b="{goal}" op="ge" value="0.14"/>
        <Tilt name="still_upright" object="bottle" op="le" value="5"/>
        <Direct name="position_freely" object="bottle"/>
        <KeepOut name="clear_of_cup_a_2" object="bottle" obstacle="cup_a" margin="0.005"/>
        <KeepOut name="clear_of_cup_b_2" object="bottle" obstacle="cup_b" margin="0.005"/>
        <KeepOut name="clear_of_cup_c_2" object="bottle" obstacle="cup_c" margin="0.005"/>
        <KeepOut name="clear_of_obstacle_2" object="bottle" obstacle="obstacle" margin="0.005"/>
      </Sequence>
      <Sequence name="pour">
        <Tilt name="tilted" object="bottle" op="gt" value="5"/>
        <RotateAbout name="pour_about_centre" object="bottle" point="centre" target="{goal}"/>
        <KeepOut name="clear_of_cup_a_3" object="bottle" obstacle="cup_a" margin="0.005"/>
        <KeepOut name="clear_of_cup_b_3" object="bottle" obstacle="cup_b" margin="0.005"/>
        <KeepOut name="clear_of_cup_c_3" object="bottle" obstacle="cup_c" margin="0.005"/>
        <KeepOut name="clear_of_obstacle_3" object="bottle" obstacle="obstacle" margin="0.005"/>
      </Sequence>
      <Sequence name="tip">
        <InferGoal name="still_sure" object="bottle" candidates="cup_a,cup_b,cup_c" output="{goal}" confidence="0.8"/>
        <Distance name="close" a="bottle" b="{goal}" op="lt" value="0.14"/>
        <RotateAbout name="tip_about_centre" object="bottle" point="centre" target="{goal}"/>
        <KeepOut name="clear_of_cup_a_4" object="bottle" obstacle="cup_a" margin="0.005"/>
        <KeepOut name="clear_of_cup_b_4" object="bottle" obstacle="cup_b" margin="0.005"/>
        <KeepOut name="clear_of_cup_c_4" object="bottle" obstacle="cup_c" margin="0.005"/>
        <KeepOut name="clear_of_obstacle_4" object="bottle" obstacle="obstacle" margin="0.005"/>
      </Sequence>
      <Sequence name="free">
        <Direct name="move_freely" object="bottle"/>
        <KeepOut name="clear_of_cup_a_5" object="bottle" obstacle="cup_a" margin="0.005"/>
        <KeepOut name="clear_of_cup_b_5" object="bottle" obstacle="cup_b" margin="0.005"/>
        <KeepOut name="clear_of_cup_c_5" object="bottle" obstacle="cup_c" margin="0.005"/>
        <KeepOut name="clear_of_obstacle_5" object="bottle" obstacle="obstacle" margin="0.005"/>
      </Sequence>
    </Fallback>
  </BehaviorTree>
</root>
