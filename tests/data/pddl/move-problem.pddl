(define (problem move-1) (:domain move)
  (:OBJECTS RoomA roomb - room ball1 - ball)
  (:INIT (at-robot rooma) (at ball1 rooma) (free))
  (:goal (and (at ball1 roomb))))
