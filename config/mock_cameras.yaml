# mock_cameras private params (~...): the mock robot's two eyes.
width: 640                # MiRo-E's default 640x360 ("frame=360w")
height: 360
rate: 15.0                # Hz per camera
jpeg_quality: 80
person_view:              # the person stands in front of the robot's body
  distance: 0.4           # m from the cameras to the face
  face_height: 0.42       # m above the floor (kneeling or sitting by the robot)
  face_size: 0.2          # m, chin to crown: each photo is cropped round its face and sized so the face spans this
  photo_height: 0.55      # m a whole photo spans when no single face is found in it
  sway: 0.05              # m sideways, slowly
  sway_period: 9.0
  photo_period: 6.0       # s each of the persona's photos is shown
ball:                     # the blue ball on the floor, odometry frame
  present: true
  x: 0.9
  y: 0.3
  diameter: 0.055
