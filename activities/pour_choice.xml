<?xml version="1.0" encoding="UTF-8"?>
<!--
  Pouring into the cup the user means, one of three (scene activities/pour_choice.toml). The
  tree is not told which: InferGoal infers it from the input and writes it to the blackboard
  entry {goal}, which the other nodes read. Phases in priority order:
    approach     sure of the goal (p >= 0.8), upright, 0.15-0.30 m from it: only along the line
    free_motion  farther than 0.30 m from the goal: move freely
    pour         tilted (> 5 deg) near the goal: only tip further or back
    tip          sure of the goal, upright and close: pushing towards it tips the bottle
    unsure       near a cup but not sure which is meant: move freely
  InferGoal comes first in the first phase, so {goal} is written on every tick before any
  node reads it; its belief integrates the input of every tick. In every phase the bottle
  keeps 5 mm clear of every cup (KeepOut after the phase's motion).
-->
<root BTCPP_format="4" main_tree_to_execute="PourChoice">
  <BehaviorTree ID="PourChoice">
    <Fallback name="pour_choice">
      <Sequence name="approach">
        <InferGoal name="sure_of_the_goal" object="bottle" candidates="cup_a,cup_b,cup_c" output="{goal}" confidence="0.8"/>
        <Distance name="near_the_goal" a="bottle" b="{goal}" op="le" value="0.30"/>
        <Distance name="not_close" a="bottle" b="{goal}" op="ge" value="0.15"/>
        <Tilt name="upright" object="bottle" op="le" value="5"/>
        <ProjectToLine name="project_to_goal" object="bottle" target="{goal}"/>
        <KeepOut name="clear_of_cup_a_1" object="bottle" obstacle="cup_a" margin="0.005"/>
        <KeepOut name="clear_of_cup_b_1" object="bottle" obstacle="cup_b" margin="0.005"/>
        <KeepOut name="clear_of_cup_c_1" object="bottle" obstacle="cup_c" margin="0.005"/>
      </Sequence>
      <Sequence name="free_motion">
        <Distance name="far_from_the_goal" a="bottle" b="{goal}" op="gt" value="0.30"/>
        <Direct name="move_freely" object="bottle"/>
        <KeepOut name="clear_of_cup_a_2" object="bottle" obstacle="cup_a" margin="0.005"/>
        <KeepOut name="clear_of_cup_b_2" object="bottle" obstacle="cup_b" margin="0.005"/>
        <KeepOut name="clear_of_cup_c_2" object="bottle" obstacle="cup_c" margin="0.005"/>
      </Sequence>
      <Sequence name="pour">
        <Tilt name="tilted" object="bottle" op="gt" value="5"/>
        <RotateAbout name="pour_about_centre" object="bottle" point="centre" target="{goal}"/>
        <KeepOut name="clear_of_cup_a_3" object="bottle" obstacle="cup_a" margin="0.005"/>
        <KeepOut name="clear_of_cup_b_3" object="bottle" obstacle="cup_b" margin="0.005"/>
        <KeepOut name="clear_of_cup_c_3" object="bottle" obstacle="cup_c" margin="0.005"/>
      </Sequence>
      <Sequence name="tip">
        <InferGoal name="still_sure" object="bottle" candidates="cup_a,cup_b,cup_c" output="{goal}" confidence="0.8"/>
        <RotateAbout name="tip_about_centre" object="bottle" point="centre" target="{goal}"/>
        <KeepOut name="clear_of_cup_a_4" object="bottle" obstacle="cup_a" margin="0.005"/>
        <KeepOut name="clear_of_cup_b_4" object="bottle" obstacle="cup_b" margin="0.005"/>
        <KeepOut name="clear_of_cup_c_4" object="bottle" obstacle="cup_c" margin="0.005"/>
      </Sequence>
      <Sequence name="unsure">
        <Direct name="move_while_unsure" object="bottle"/>
        <KeepOut name="clear_of_cup_a_5" object="bottle" obstacle="cup_a" margin="0.005"/>
        <KeepOut name="clear_of_cup_b_5" object="bottle" obstacle="cup_b" margin="0.005"/>
        <KeepOut name="clear_of_cup_c_5" object="bottle" obstacle="cup_c" margin="0.005"/>
      </Sequence>
    </Fallback>
  </BehaviorTree>
</root>
