# A bakery in YAML: two loaves, a baker and a robot named oven_bot; dough is kneaded either by the
# baker (fast) or the robot (slow) - an Or node with three branches, one of them (the mixer) unused
# because it is unpowered; the oven is a passive process of capacity 1; a wide 14x6 layout.
domain:
  name: bakery
  requirements: [":typing", ":negative-preconditions", ":hierarchy", ":xcook"]
  types: [dough - object, tin - object, loaf-dough - dough]
  predicates:
    - {name: at, parameters: ["?o - object", "?s - station"]}
    - {name: holding, parameters: ["?a - agent", "?o - object"]}
    - {name: hand-empty, parameters: ["?a - agent"]}
    - {name: kneaded, parameters: ["?d - dough"]}
    - {name: in-tin, parameters: ["?d - dough", "?t - tin"]}
    - {name: baked, parameters: ["?d - dough"]}
    - {name: sold, parameters: ["?d - dough"]}
    - {name: powered, parameters: ["?s - station"]}
  actions:
    - name: pick
      parameters: ["?a - agent", "?o - object", "?s - station"]
      location: "?s"
      duration: 1.0
      precondition: ["(at ?o ?s)", "(hand-empty ?a)"]
      effect: ["(holding ?a ?o)", "(not (at ?o ?s))", "(not (hand-empty ?a))"]
    - name: place
      parameters: ["?a - agent", "?o - object", "?s - station"]
      location: "?s"
      duration: 1.0
      precondition: ["(holding ?a ?o)"]
      effect: ["(at ?o ?s)", "(hand-empty ?a)", "(not (holding ?a ?o))"]
    - name: knead
      parameters: ["?a - agent", "?d - dough"]
      location: bench
      duration: {baker: 3.0, oven_bot: 6.0}
      precondition: ["(at ?d bench)", "(hand-empty ?a)", "(not (kneaded ?d))"]
      effect: ["(kneaded ?d)"]
    - name: mix
      parameters: ["?a - agent", "?d - dough"]
      location: mixer-01
      duration: 2.0
      precondition: ["(at ?d mixer-01)", "(powered mixer-01)", "(hand-empty ?a)"]
      effect: ["(kneaded ?d)"]
    - name: fill-tin
      parameters: ["?a - agent", "?d - dough", "?t - tin"]
      location: bench
      duration: 1.0
      precondition: ["(holding ?a ?d)", "(kneaded ?d)", "(at ?t bench)"]
      effect: ["(in-tin ?d ?t)", "(hand-empty ?a)", "(not (holding ?a ?d))"]
    - name: bake
      parameters: ["?a - agent", "?d - dough", "?t - tin"]
      location: oven
      passive: true
      duration: 7.0
      precondition: ["(at ?t oven)", "(in-tin ?d ?t)", "(hand-empty ?a)", "(not (baked ?d))"]
      effect: ["(baked ?d)"]
    - name: sell
      parameters: ["?a - agent", "?d - dough", "?t - tin"]
      location: till
      agents: [oven_bot]
      duration: {oven_bot: 1.0}
      precondition: ["(holding ?a ?t)", "(in-tin ?d ?t)", "(baked ?d)"]
      effect: ["(sold ?d)", "(hand-empty ?a)", "(not (holding ?a ?t))"]
  tasks:
    - {name: bread, parameters: ["?d - dough", "?t - tin"]}
    - {name: work-dough, parameters: ["?d - dough"]}
    - {name: shape, parameters: ["?d - dough", "?t - tin"]}
    - {name: bake-loaf, parameters: ["?d - dough", "?t - tin"]}
    - {name: sell-loaf, parameters: ["?d - dough", "?t - tin"]}
  methods:
    - name: bread-steps
      parameters: ["?d - dough", "?t - tin"]
      task: (bread ?d ?t)
      ordered: true
      subtasks: ["(work-dough ?d)", "(shape ?d ?t)", "(bake-loaf ?d ?t)", "(sell-loaf ?d ?t)"]
    - name: baker-kneads
      parameters: ["?d - dough"]
      task: (work-dough ?d)
      probability: 0.5
      ordered: true
      subtasks: ["(pick baker ?d flour-bin)", "(place baker ?d bench)", "(knead baker ?d)"]
    - name: bot-kneads
      parameters: ["?d - dough"]
      task: (work-dough ?d)
      probability: 0.3
      ordered: true
      subtasks: ["(pick oven_bot ?d flour-bin)", "(place oven_bot ?d bench)", "(knead oven_bot ?d)"]
    - name: machine-mixes
      parameters: ["?d - dough", "?a - agent"]
      task: (work-dough ?d)
      probability: 0.2
      ordered: true
      subtasks: ["(pick ?a ?d flour-bin)", "(place ?a ?d mixer-01)", "(mix ?a ?d)",
                 "(pick ?a ?d mixer-01)", "(place ?a ?d bench)"]
    - name: tin-it
      parameters: ["?d - dough", "?t - tin", "?a - agent"]
      task: (shape ?d ?t)
      ordered: true
      subtasks: ["(pick ?a ?d bench)", "(fill-tin ?a ?d ?t)"]
    - name: into-oven
      parameters: ["?d - dough", "?t - tin", "?a - agent"]
      task: (bake-loaf ?d ?t)
      ordered: true
      subtasks: ["(pick ?a ?t bench)", "(place ?a ?t oven)", "(bake ?a ?d ?t)"]
    - name: to-till
      parameters: ["?d - dough", "?t - tin", "?a - agent"]
      task: (sell-loaf ?d ?t)
      ordered: true
      subtasks: ["(pick ?a ?t oven)", "(sell ?a ?d ?t)"]
problem:
  name: two-loaves
  domain: bakery
  objects: [dough-a - loaf-dough, dough-b - loaf-dough, tin1 - tin, tin2 - tin]
  agents:
    - {name: baker, start: b, speed: 1.0, kind: human}
    - {name: oven_bot, start: o, speed: 0.9, kind: robot}
  layout:
    - "XXXFXXXXXXMXXX"
    - "X            X"
    - "B  b         O"
    - "X            X"
    - "X         o  X"
    - "XXXXXXXTXXXXXX"
  stations:
    - {symbol: F, name: flour-bin}
    - {symbol: B, name: bench}
    - {symbol: M, name: mixer-01}
    - {symbol: O, name: oven, capacity: 1}
    - {symbol: T, name: till}
  init: ["(at dough-a flour-bin)", "(at dough-b flour-bin)", "(at tin1 bench)", "(at tin2 bench)",
         "(hand-empty baker)", "(hand-empty oven_bot)"]
  htn:
    subtasks: [{id: l1, task: (bread dough-a tin1)}, {id: l2, task: (bread dough-b tin2)}]
  goal: ["(sold dough-a)", "(sold dough-b)"]
