<?xml version="1.0" encoding="UTF-8"?>
<!-- A BehaviorTree.CPP v4 document run as it is: bt run trees/examples/hello_btcpp.xml
     (one agent named main, no physics; Timeout, Wait and the SubTree's ports run on the sim clock). -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence memory="true">
      <SetBlackboard value="0.5" key="{pause}"/>
      <SubTree ID="Greet" name="greet" seconds="{pause}" text="hello from BT.CPP XML"/>
      <Timeout duration="2.0">
        <Wait duration="1.0"/>
      </Timeout>
      <Inverter>
        <CheckBlackboard value="{pause}" expected="1.0" operator="ge"/>
      </Inverter>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Greet">
    <Sequence memory="true">
      <Wait duration="{seconds}"/>
      <Log message="{text}"/>
    </Sequence>
  </BehaviorTree>
</root>
