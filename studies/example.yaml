# An example study file for `xcook serve SPEC --study studies/example.yaml` (docs/server.md).
# Every key is optional: what is left out keeps the built-in protocol's default. A key the model
# does not know, a wrong type or a bad value is an error with this file's line and column.

title: Cooking together with a robot

# The consent page: each text is a paragraph; the participant ticks "I agree" and starts, or
# declines (then nothing is stored and the platform's no_consent_code is shown).
consent:
  text: >-
    In this study you cook in a small virtual kitchen together with a robot. It takes about 15
    minutes: instructions, a short training alone, the task with the robot, and a questionnaire.
    We record your key presses, the game's state and your answers, with no name or address.
  researcher: "Researcher: Dr. A. Example, Robotics Lab, Example University (a.example@uni.example)."
  ethics: "Approved by the Example University ethics board, reference EX-2026-042."
  withdrawal: >-
    Taking part is voluntary. You can stop at any time by closing the page; to withdraw your data
    afterwards, write to the researcher with your participant id.
  retention: "The anonymous data is kept for 10 years on the university's servers, then deleted."

# The between-subject conditions and their shares: 1:1:1 is a balanced design. A condition is
# drawn among those furthest below their share of the participants who finished or still play;
# a dropout (inactive past the timeout) or an exclusion frees its slot.
conditions: {mind: 1, heuristic: 1, control: 1}

tries: 3                  # training tries (0: no training)
training_time: 60         # seconds per training try
time_limit: 300           # seconds of the main task (left out: the spec's / --params' max_time)
inactivity_timeout: 600   # wall-clock seconds without a request or a connected game: the session is closed
keyboard_required: false  # true: phones and tablets see "this study needs a keyboard" before the consent

# The comprehension quiz, after the instructions and before the training. All answers right
# passes; failing it `attempts` times excludes the participant (as failing every training try does).
quiz:
  attempts: 2
  questions:
    - id: act
      text: How do you pick up, put down or cut something?
      options:
        - Click on it with the mouse
        - Stand next to its station, face it, and press space (or Do)
        - Wait for the robot to do it
      answer: Stand next to its station, face it, and press space (or Do)
    - id: explain
      text: What may the robot show you during the task?
      options:
        - An explanation of what it expects each of you to do next
        - Nothing at all
        - A score
      answer: An explanation of what it expects each of you to do next

# The survey's items, in order. kind: likert (1-7, the default), choice (options), number (low,
# high) or text. `conditions` lists who is asked (left out: everyone): the control condition gives
# no explanations, so it is not asked whether they helped.
survey:
  - {id: helpful, text: "The robot's explanations were helpful.", conditions: [mind, heuristic]}
  - {id: efficient, text: The robot and I worked together efficiently.}
  - {id: understood, text: I understood what the robot was doing.}
  - {id: trust, text: I would work with this robot again.}
  - {id: age, text: Age, kind: number, low: 18, high: 120, required: false}
  - {id: games, text: "How often do you play video games?", kind: choice, options: [never, sometimes, often], required: false}
  - {id: comments, text: Comments, kind: text, required: false}

# An instructed-response item shown among the 1-7 items; another answer fails the attention check.
attention:
  text: To show that you read the questions, please choose 2 here.
  answer: 2

# The manipulation check: the answer each condition should give (a condition not listed is not asked).
manipulation:
  text: During the task, did the robot explain to you what it expected you to do?
  options: ["yes", "no", "I don't remember"]
  expected: {mind: "yes", heuristic: "yes", control: "no"}

# The recruitment platform. Prolific: the study URL is https://HOST/?PROLIFIC_PID={{%PROLIFIC_PID%}}&STUDY_ID={{%STUDY_ID%}}&SESSION_ID={{%SESSION_ID%}}
# MTurk: the HIT's link gets workerId, assignmentId and hitId. The last page shows the code and,
# with `redirect`, sends the participant there ({code} is replaced by the code).
platform:
  name: prolific
  completion_code: C1A2B3C4
  no_consent_code: NOCONSENT
  excluded_code: SCREENED
  redirect: "https://app.prolific.com/submissions/complete?cc={code}"
