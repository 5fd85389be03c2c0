# Two agents in a world without physics: each prepares for a different time, then both start the
# shared phase in the same tick (Sync start) and leave it together (Sync finish).
name: handshake
world: {scene: none, seed: 0, tick_hz: 20, max_sim_time: 30}
agents:
  alice: {tree: handshake/party.yaml, blackboard: {prepare_s: 1.0, work_s: 0.5}}
  bob:   {tree: handshake/party.yaml, blackboard: {prepare_s: 2.5, work_s: 1.5}}
