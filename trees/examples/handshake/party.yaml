Sequence:
  name: party
  memory: true
  children:
    - Wait: {name: prepare, duration: "{prepare_s}"}
    - Sync:
        barrier: go
        child:
          Log: {message: "starting together"}
    - Sync:
        barrier: done
        mode: finish
        timeout: 10.0
        child:
          Wait: {name: work, duration: "{work_s}"}
    - SetBlackboard: {value: true, key: "{finished}"}
