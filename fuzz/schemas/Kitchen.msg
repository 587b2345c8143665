# Every primitive, bounded strings, fixed arrays, constants and defaults.
int8 LOW=-128 # constant
uint64 HIGH = 18446744073709551615
string GREETING="hello # not a comment"
bool flag true
byte b
char c
int8 i8
uint8 u8 200
int16 i16
uint16 u16
int32 i32 -5
uint32 u32
int64 i64
uint64 u64
float32 f32 1.5
float64 f64
string s "default # value"
string<=5 short_s
string<=3[2] fixed_short_strings
string<=4[<=3] bounded_short_strings
bool[3] bools
int8[] i8s
char[2] chars
uint8[4] fixed_bytes
byte[<=6] bounded_bytes
uint8 after_bytes   # checks alignment after a byte array
int16[<=3] i16s
float32[2] f32s [1.0, 2.0]
uint64[] u64s
float64[<=4] f64s
Point p
geometry_msgs/Vector3[2] vectors
builtin_interfaces/Time[<=2] times
Header header
Point[] points
===
MSG: pumatest/Point
# short names resolve within the package first
float32 x
int64 y
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
